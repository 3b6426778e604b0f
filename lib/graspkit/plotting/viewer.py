"""A 3-D figure the reader turns with the mouse: points, segments and triangles in one canvas.

:func:`rotatable_figure` writes the geometry it is given as JSON into a small HTML page
fragment: a ``<canvas>`` and about sixty lines of inline JavaScript that project the
geometry, paint the triangles back to front, and turn the view while the reader drags
(mouse, pen or touch). Nothing is fetched, nothing is rendered in Python, so it costs no
time in a notebook and a few kilobytes in the page. It turns wherever its script runs:
an exported HTML page, or JupyterLab for outputs it trusts. Without JavaScript the
canvas stays empty and its label (title and legend) remains.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from graspkit.validation import as_float_array

__all__ = ["Layer", "RotatableFigure", "rotatable_figure"]

_SCRIPT = """
(function () {
  const d = %(data)s, canvas = document.getElementById(d.id), g = canvas.getContext("2d");
  let yaw = d.yaw, pitch = d.pitch, drag = null;
  function project(p) {
    const x = (p[0] - d.center[0]) * d.scale, y = (p[1] - d.center[1]) * d.scale,
      z = (p[2] - d.center[2]) * d.scale, cy = Math.cos(yaw), sy = Math.sin(yaw),
      cp = Math.cos(pitch), sp = Math.sin(pitch), x1 = cy * x + sy * y, y1 = -sy * x + cy * y;
    const r = 0.36 * Math.min(canvas.width, canvas.height);
    return [canvas.width / 2 + r * x1, canvas.height / 2 + 14 - r * (cp * z + sp * y1),
      cp * y1 - sp * z];
  }
  function draw() {
    g.clearRect(0, 0, canvas.width, canvas.height);
    const items = [];
    d.layers.forEach(function (layer) {
      layer.triangles.forEach(function (t) {
        const q = t.map(project);
        items.push([(q[0][2] + q[1][2] + q[2][2]) / 3, "t", q, layer]);
      });
      layer.segments.forEach(function (s) {
        const q = s.map(project);
        items.push([(q[0][2] + q[1][2]) / 2, "s", q, layer]);
      });
      layer.points.forEach(function (p) {
        const q = project(p);
        items.push([q[2], "p", q, layer]);
      });
    });
    d.axes.forEach(function (a) {
      const q = a.ends.map(project);
      items.push([-1e9, "a", q, a]);
    });
    items.sort(function (a, b) { return b[0] - a[0]; });
    items.forEach(function (item) {
      const q = item[2], layer = item[3];
      g.globalAlpha = item[1] === "t" ? layer.alpha : 1;
      g.strokeStyle = g.fillStyle = item[1] === "a" ? "#444" : layer.color;
      g.beginPath();
      if (item[1] === "p") { g.arc(q[0], q[1], 3.5, 0, 2 * Math.PI); g.fill(); return; }
      g.moveTo(q[0][0], q[0][1]);
      q.slice(1).forEach(function (v) { g.lineTo(v[0], v[1]); });
      if (item[1] === "t") {
        g.closePath(); g.fill(); g.globalAlpha = 1; g.lineWidth = 0.4; g.stroke();
      } else {
        g.lineWidth = item[1] === "a" ? 1 : 2; g.stroke();
      }
      if (item[1] === "a") {
        g.font = "13px sans-serif"; g.fillText(layer.label, q[1][0] + 4, q[1][1]);
      }
    });
    g.globalAlpha = 1; g.fillStyle = "#000"; g.font = "bold 14px sans-serif";
    g.fillText(d.title, 8, 18);
    g.font = "12px sans-serif";
    d.layers.filter(function (l) { return l.label; }).forEach(function (l, i) {
      g.fillStyle = l.color; g.fillRect(8, 30 + 16 * i, 10, 10);
      g.fillStyle = "#000"; g.fillText(l.label, 24, 39 + 16 * i);
    });
    g.fillStyle = "#777"; g.fillText("drag to turn", 8, canvas.height - 8);
  }
  canvas.addEventListener("pointerdown", function (e) {
    drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointerup", function () { drag = null; });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) return;
    yaw -= 0.01 * (e.clientX - drag[0]);
    pitch = Math.max(-1.55, Math.min(1.55, pitch + 0.01 * (e.clientY - drag[1])));
    drag = [e.clientX, e.clientY]; draw();
  });
  draw();
})();
"""


@dataclass(frozen=True)
class Layer:
    """One kind of thing drawn in one colour, named in the legend by ``label`` (if not empty).

    ``points`` is m x 3, ``segments`` s x 2 x 3 (start and end), ``triangles`` t x 3 x 3;
    any may be empty. ``alpha`` is the opacity of the triangles.
    """

    label: str
    color: str
    points: object = ()
    segments: object = ()
    triangles: object = ()
    alpha: float = 0.35


def _geometry(value: object, name: str, shape: tuple[int, ...]) -> np.ndarray:
    array = as_float_array(value, name) if np.size(value) else np.empty((0, *shape))
    if array.ndim != len(shape) + 1 or array.shape[1:] != shape:
        expected = " x ".join(["k", *map(str, shape)])
        raise ValueError(f"{name}: expected an array of shape {expected}, got {array.shape}")
    return array


class RotatableFigure:
    """The figure's HTML, shown by IPython as a ``text/html`` output."""

    def __init__(self, html: str, title: str) -> None:
        self.html, self.title = html, title

    def _repr_html_(self) -> str:
        return self.html

    def __repr__(self) -> str:
        return f"<rotatable figure: {self.title}>"


def rotatable_figure(
    title: str,
    layers: Sequence[Layer],
    labels: Sequence[str] = ("x", "y", "z"),
    size: tuple[int, int] = (460, 380),
    view: tuple[float, float] = (30.0, -60.0),
) -> RotatableFigure:
    """Return a 3-D figure of ``layers`` that the reader turns by dragging it.

    Parameters
    ----------
    title : str
        Drawn at the top.
    layers : sequence of Layer
        What to draw, each in its colour; labelled layers make the legend.
    labels : three str
        The names of the x, y and z axes, drawn at the ends of three axis lines.
    size : (int, int)
        Width and height of the canvas in pixels.
    view : (float, float)
        The initial elevation and azimuth in degrees (matplotlib's defaults).

    Returns
    -------
    RotatableFigure
        Displayed as the figure when it is the last expression of a cell.

    Raises
    ------
    ValueError
        If a layer's geometry has the wrong shape, nothing is drawn, or ``labels`` is not
        three names.

    Examples
    --------
    >>> cloud = Layer("points", "#d62728", points=[[0, 0, 0], [1, 1, 1]])
    >>> edge = Layer("", "#1f77b4", segments=[[[0, 0, 0], [1, 0, 0]]])
    >>> figure = rotatable_figure("Two points", [cloud, edge], labels=("a", "b", "c"))
    >>> figure
    <rotatable figure: Two points>
    >>> "<canvas" in figure.html, "http" in figure.html
    (True, False)
    >>> rotatable_figure("Nothing", [Layer("empty", "#000")])
    Traceback (most recent call last):
    ...
    ValueError: layers: expected something to draw, got no points, segments or triangles
    """
    if len(labels) != 3:
        raise ValueError(f"labels: expected three axis names, got {len(labels)}")
    shaped = []
    for i, layer in enumerate(layers):
        shaped.append(
            {
                "label": str(layer.label),
                "color": str(layer.color),
                "alpha": float(layer.alpha),
                "points": _geometry(layer.points, f"layers[{i}].points", (3,)),
                "segments": _geometry(layer.segments, f"layers[{i}].segments", (2, 3)),
                "triangles": _geometry(layer.triangles, f"layers[{i}].triangles", (3, 3)),
            }
        )
    every = [
        np.reshape(layer[k], (-1, 3))
        for layer in shaped
        for k in ("points", "segments", "triangles")
    ]
    every = np.vstack(every)
    if len(every) == 0:
        raise ValueError("layers: expected something to draw, got no points, segments or triangles")
    low, high = every.min(axis=0), every.max(axis=0)
    span = float(np.max(high - low)) or 1.0
    axes = [
        {"label": str(label), "ends": [low.tolist(), (low + span * np.eye(3)[k] * 0.5).tolist()]}
        for k, label in enumerate(labels)
    ]
    data = {
        "title": str(title),
        "center": ((low + high) / 2).tolist(),
        "scale": 2.0 / span,
        "pitch": float(np.radians(view[0])),
        "yaw": float(np.radians(view[1] + 90.0)),
        "axes": axes,
        "layers": [
            {
                key: value.tolist() if isinstance(value, np.ndarray) else value
                for key, value in layer.items()
            }
            for layer in shaped
        ],
    }
    text = json.dumps(data, separators=(",", ":"))
    data["id"] = "graspkit-view-" + hashlib.sha1(text.encode()).hexdigest()[:12]
    width, height = (int(v) for v in size)
    legend = ", ".join(layer["label"] for layer in shaped if layer["label"])
    html = (
        '<div class="graspkit-rotatable" style="display:inline-block">'
        f'<canvas id="{data["id"]}" width="{width}" height="{height}" '
        'style="border:1px solid #ddd;touch-action:none;cursor:grab" '
        f'aria-label="{_escape(title)}: {_escape(legend)}"></canvas>'
        f"<script>{_SCRIPT % {'data': _script_json(data)}}</script></div>"
    )
    return RotatableFigure(html, str(title))


def _script_json(data: dict) -> str:
    """JSON that cannot close the script element it is written into."""
    return json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
