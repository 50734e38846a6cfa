"""Scoring pose estimates against ground truth the way the field does (BOP-style)."""
