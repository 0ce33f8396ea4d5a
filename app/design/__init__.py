"""Shaper design: the service behind the Design tab and /api/design (service), its
child-process runner (jobs), the recommender, follow designs and the mode adapters."""
