# Profile "cpu" (the default, copied to params.yaml): sized for a 2-core laptop CPU, the
# whole DAG in about 70 minutes (67 measured); shows the paper's trends, not its numbers.
