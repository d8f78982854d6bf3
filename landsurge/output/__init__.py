"""Output writers for landsurge runs.

* :mod:`landsurge.output.files` - atomic text/JSON writes and the probe time series
  (CSV + formatted XLSX).
* :mod:`landsurge.output.vtk` - particle snapshots as ``.vtu`` files plus a ParaView
  ``.pvd`` collection.
* :mod:`landsurge.output.plots` - PNG figures of probe signals, optionally against
  experimental data.

The submodules are not imported here, so that importing one writer does not pull in
the dependencies (matplotlib, openpyxl, pyevtk) of the others.
"""
