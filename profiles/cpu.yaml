# Profile "cpu" (the default, copied to params.yaml): sized for a 2-core laptop CPU, the
# whole DAG within an hour; shows the paper's trends, not its numbers.
