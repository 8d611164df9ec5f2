import re

import pandas as pd
import plotly.graph_objects as go
import plotly.offline

from wheeliekit.reports.html import Page, dumps


def test_page_is_self_contained_and_escapes_labels():
    nasty = '<script>alert("x")</script>'
    page = Page(f"title {nasty}")
    page.chart("chart", go.Figure(go.Scatter(x=[0, 1], y=[1, 2], name=nasty)))
    page.table("table", pd.DataFrame({"name": [nasty], "v": [1.5]}))
    html = page.render()
    assert nasty not in html  # neither in the title, the table nor the chart JSON
    assert "&lt;script&gt;" in html
    assert not re.search(r"<script[^>]+src=", html)  # Plotly is inline, nothing fetched
    own = html.replace(plotly.offline.get_plotlyjs().replace("</script", "<\\/script"), "")
    assert len(own) < 100_000 and not re.search(r"(href|src)=\"https?://", own)
    assert "Plotly.newPlot" in html and "default-src 'none'" in html


def test_dumps_is_strict_json():
    assert dumps({"a": float("nan"), "b": [float("inf")]}) == '{"a": null, "b": [null]}'
