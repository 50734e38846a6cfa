"""The command-line interface, and the only package that imports typer.

A thin layer: each command parses its arguments, calls one job of
:mod:`kbtool.tasks` (or a library function) and renders the result as text or
JSON.  Library modules are imported inside the commands so ``kbtool --help``
stays fast.
"""
