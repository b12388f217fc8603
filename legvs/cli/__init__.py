"""The ``legvs`` command line: the parser, its sub-commands and the console."""
