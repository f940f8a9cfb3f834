"""tfd-fast benchmark suite: ``python -m benchmarks`` (or ``make bench``)."""
