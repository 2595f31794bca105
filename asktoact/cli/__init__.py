"""The `ask-to-act` command line: the entry point (`main`) and one module per top-level command.

Command-line parsing lives only here; the library packages never read `sys.argv`.
"""
