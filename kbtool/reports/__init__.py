"""What a job shows a person: recognition overlays and likelihood plots, plan snapshots."""
