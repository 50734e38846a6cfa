"""The command-line interface, and the only package that imports typer.

A thin layer: it parses arguments, calls one library function and renders the result.
"""
