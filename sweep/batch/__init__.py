"""Many runs: the table of cases (``cases``), blocks of it run in parallel threads
(``blocks``) or on Dask workers (``distributed``), a sweep in memory or streamed to a
file (``runner``, ``streamed``) and its amplitude-period map (``period_map``)."""
