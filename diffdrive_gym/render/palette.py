"""The renderer's colours (RGB); public so tests, callers and the web pages find things in a
frame by colour and draw as ``render_mode="rgb_array"`` does."""

BACKGROUND = (247, 248, 250)
GRID_COLOUR = (226, 230, 236)
LINE_COLOUR = (234, 118, 24)
GOAL_COLOUR = (22, 163, 74)
TRAIL_COLOUR = (37, 99, 235)
BODY_COLOUR = (51, 65, 85)
BODY_EDGE = (15, 23, 42)
BODY_MARK = (226, 232, 240)
SHADOW_COLOUR = (222, 226, 232)
WHEEL_COLOUR = (28, 28, 32)
TREAD_COLOUR = (190, 190, 198)
TEXT_COLOUR = (15, 23, 42)
TEXT_MUTED = (100, 116, 139)
WARNING_COLOUR = (220, 38, 38)
PANEL_COLOUR = (255, 255, 255, 230)
PANEL_EDGE = (214, 219, 226)


def blend(colour_a: tuple[int, ...], colour_b: tuple[int, ...], weight: float) -> tuple[int, ...]:
    """(1 - weight) a + weight b, per channel, rounded."""
    return tuple(round(a + (b - a) * weight) for a, b in zip(colour_a, colour_b, strict=True))
