"""Semantic checks of knowledge files, one module per file kind.

Each check takes the run's :class:`~kbtool.knowledge.context.Context`, a parsed
document and its model, reports what it finds and never raises for bad input.
"""
