# One worker process per core (workers: null), each training one program at a time.
backend: processes
workers: null
