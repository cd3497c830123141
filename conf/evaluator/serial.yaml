# Everything in this process, one program after the other.
backend: serial
workers: 1
