"""Editing by sketch: capture a view's contour, redraw it, optimise the latent to follow it."""
