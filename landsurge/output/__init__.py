"""Output writers for landsurge runs (ground floor).

* :mod:`landsurge.output.files` - atomic text/JSON writes, the result files' names and the probe time series
  (CSV + formatted XLSX).
* :mod:`landsurge.output.vtk` - particle snapshots as ``.vtu`` files plus a ParaView ``.pvd`` collection.

The submodules are not imported here, so that importing one writer does not pull in the dependencies (openpyxl,
pyevtk) of the other.
"""
