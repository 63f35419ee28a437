"""The acceptance desk: a specification (schema, loading, the test plan it needs), the verdict
of one damper against it and its report (:mod:`~dampfit.acceptance.spec`), and lots of
dampers in one batch on Dask (:mod:`~dampfit.acceptance.fleet`).  Sits above
:mod:`dampfit.fitting`."""
