"""Manipulation regions (Sec. IV-A): reachability maps, inverse reachability, narrow passages."""
