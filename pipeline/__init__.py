"""eclimb.pipeline: the offline half (table builds). May import eclimb.runtime."""
