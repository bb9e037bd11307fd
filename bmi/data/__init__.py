"""Motion data: the dataset's file format, checks, conversion, fetching, synthetic motions."""
