"""Experiments over many closed-loop runs: sweep specifications (:mod:`.spec`), their runs
on a Dask cluster (:mod:`.sweep`) and their figures (:mod:`.figures`)."""
