"""One module per `phd-cosim` subcommand that is more than a few lines; each has `register(subparsers)`."""
