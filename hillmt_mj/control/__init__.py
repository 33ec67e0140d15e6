"""The Controller: the mjcb_control callback that drives units and drag sites, compiled."""
