"""The shipped example studies (scenes and case tables), installed with the package as landsurge.studies."""
