# Ray: an existing cluster (address: ray://host:10001 or auto), or a local Ray started here
# with `workers` CPUs (null: all cores). One CPU per training. Needs the `ray` extra.
backend: ray
workers: null
address: null
