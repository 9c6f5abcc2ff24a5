"""The analysis: reads job records (the typed :class:`JobResult`, results I/O, statistics,
tables, ranking, report, page, gate). It never imports the harness."""
