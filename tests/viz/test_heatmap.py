"""Option value heat maps (Figure 10), the data and the drawing: futures, JSON, PNG and SVG."""

from fdo.envs.grid.render import text_rows
from fdo.evaluate.fig10 import option_heatmaps
from fdo.logic import Literal
from fdo.viz.heatmap import draw_heatmaps, future_name, parse_future

FUTURES = ["", "b", "b ; c"]


def test_futures_parse_and_name():
    assert parse_future("b ; !c") == (Literal("b"), Literal("c", negated=True))
    assert parse_future(["b", Literal("c")]) == (Literal("b"), Literal("c"))
    assert parse_future("") == ()
    assert [future_name(parse_future(f)) for f in FUTURES] == ["∅", "b", "b ; c"]


def test_json_holds_the_layout_as_text(tiny_agent, room_world, room_picture):
    maps = option_heatmaps(tiny_agent("room"), room_world, "c", [""])
    data = maps.to_json()
    without_agent = [row.replace("@", ".") for row in room_picture]
    assert data["layout"] == without_agent == text_rows(maps.layout, maps.propositions)
    assert data["futures"] == ["∅"] and data["held"] == {"green": False, "yellow": False}


def test_draw_writes_png_and_svg(tmp_path, tiny_agent, room_world):
    maps = option_heatmaps(tiny_agent("room"), room_world, "a", FUTURES[:2])
    written = draw_heatmaps(maps, tmp_path / "maps", value=True)
    assert [p.name for p in written] == ["maps.png", "maps.svg"]
    assert all(p.stat().st_size > 1000 for p in written)
    assert written[0].read_bytes()[:4] == b"\x89PNG"
