"""Shipped energy-state tables (netCDF), one per shipped vehicle."""
