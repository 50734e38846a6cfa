"""Synthetic image sets: object placements, distractors and the BOP set writer.

Ray casting itself is :mod:`kbtool.scene`; the job that renders a set is
:mod:`kbtool.tasks.render_set`.
"""
