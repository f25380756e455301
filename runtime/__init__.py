"""eclimb.runtime: the online half. Physics shared by pipeline and runtime lives here.

Never imports dask.
"""
