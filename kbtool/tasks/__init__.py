"""End-to-end jobs that read inputs, run a domain package and write their outputs.

Recognise an image set, learn colour histograms, plan (with or without vision),
run a scenario, render an image set.  The CLI calls exactly one of these per command.
"""
