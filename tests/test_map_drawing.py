"""`map show`'s drawing: labels never drawn over one another, the built-in maps keep every label, a dense map
says how many it left out."""

import warnings

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from topotrack.maps import build_map, load_map
from topotrack.plotting.maps import draw_map


def _labels(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    ax = fig.axes[0]
    texts = [t for t in ax.texts if t.get_text()]
    return texts, [t.get_window_extent(r).padded(-1) for t in texts], ax.get_title()


def _overlaps(boxes):
    return [(i, j) for i in range(len(boxes)) for j in range(i + 1, len(boxes)) if boxes[i].overlaps(boxes[j])]


@pytest.mark.parametrize("name", ["factory", "office", "piping", "straight", "curve", "composite"])
def test_built_in_maps_draw_without_overlapping_labels(name):
    m = load_map(name)
    texts, boxes, _ = _labels(draw_map(m))
    assert _overlaps(boxes) == []
    if name == "factory":  # the thesis' map keeps every node and edge label
        assert len(texts) == len(m.nodes) + len(m.edges)


def test_a_dense_map_leaves_labels_out_and_says_so():
    n = 14
    nodes = [(f"station_{r:02d}_{c:02d}", c * 0.6, r * 0.6) for r in range(n) for c in range(n)]
    edges = []
    for r in range(n):
        for c in range(n):
            a = f"station_{r:02d}_{c:02d}"
            if c + 1 < n:
                b = f"station_{r:02d}_{c + 1:02d}"
                edges.append((f"{a}-{b}", a, b, 0.6, 0.6, [(c * 0.6, r * 0.6), ((c + 1) * 0.6, r * 0.6)]))
            if r + 1 < n:
                b = f"station_{r + 1:02d}_{c:02d}"
                edges.append((f"{a}|{b}", a, b, 0.6, 0.6, [(c * 0.6, r * 0.6), (c * 0.6, (r + 1) * 0.6)]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = build_map("grid", nodes, edges)
    texts, boxes, title = _labels(draw_map(m))
    assert _overlaps(boxes) == []
    assert 0 < len(texts) < len(m.nodes) + len(m.edges)
    assert "labels left out where they would overlap" in title.replace("\n", " ")


def test_the_desk_prints_at_one_to_one_over_a4_pages(tmp_path):
    import numpy as np

    from topotrack.maps.track import track_network
    from topotrack.plotting.printing import MARGIN_MM, OVERLAP_MM, _page, print_map
    from topotrack.robot import load_profile

    m, profile = load_map("desk"), load_profile("asuro")
    path, pages = print_map(m, profile, tmp_path / "desk.pdf", "a4")
    data = path.read_bytes()
    assert data.startswith(b"%PDF") and data.count(b"/Type /Page ") == pages
    tile = np.array([210 - 2 * MARGIN_MM, 297 - 2 * MARGIN_MM]) / 1000
    xy = np.vstack([t.sample(0.005) for t in track_network(m)])
    span = xy.max(axis=0) - xy.min(axis=0) + 2 * (profile.line_width_m + 0.05)
    expected = np.prod(np.ceil((span - OVERLAP_MM / 1000) / (tile - OVERLAP_MM / 1000)))
    assert pages == expected
    fig = _page(m, profile, [t.sample(0.005) for t in track_network(m)], (0.9, 0.05), tile, (210, 297), "p")
    ax = fig.axes[0]
    # 1:1: the axes are the printable area's size in inches and show exactly that many metres
    w_in = ax.get_position().width * fig.get_size_inches()[0]
    assert w_in * 0.0254 == pytest.approx(np.diff(ax.get_xlim())[0], rel=1e-9)
    line_pt = profile.line_width_m / 0.0254 * 72
    assert ax.lines[0].get_linewidth() == pytest.approx(line_pt)
