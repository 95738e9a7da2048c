"""Quarter-car simulation around the MR damper firmware."""
