"""Tests of the self-contained HTML report."""

import base64
import io
import re
import shutil
import subprocess
from html.parser import HTMLParser
from importlib import metadata

import matplotlib.pyplot as plt
import numpy as np
import pytest

from selftrig.errors import InvalidInputError
from selftrig.report import RECONSTRUCTION_NOTICE, Figure, Section, Table, build_report

_VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
         "track", "wbr"}

_SVG = ('<svg xmlns="http://www.w3.org/2000/svg" width="120" height="60">'
        '<rect x="5" y="5" width="110" height="50" fill="#2a7"/></svg>')


class _Walker(HTMLParser):
    """Checks tag nesting and collects images, attributes and text."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.errors, self.imgs, self.attrs, self.text = [], [], [], [], []
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs.extend(attrs)
        if tag == "img":
            self.imgs.append(dict(attrs))
        if tag not in _VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"unexpected </{tag}> with open {self.stack[-3:]}")
        else:
            self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)


def _walk(path):
    w = _Walker()
    w.feed(path.read_text(encoding="utf-8"))
    w.close()
    return w


def _png_bytes():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1, 2], [0, 1, 0.5], color="tab:red")
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def _demo_sections():
    rng = np.random.default_rng(0)
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.plot(rng.standard_normal(50).cumsum(), label="x1")
    ax.fill_between(range(50), -2, 2, color="gold", alpha=0.4)
    ax.legend()
    rows = [{"method": "alg1", "count": 100, "mean_updates": 3.14159, "failures": 0},
            {"method": "rstmpc", "count": 100, "mean_updates": 5.5, "note": None}]
    sections = [
        Section("Example 2 closed loop", paragraphs=["Trajectory under Algorithm 1.", "Second."],
                tables=[Table(rows, caption="Campaign metrics")],
                figures=[Figure(fig, caption="State trajectory"),
                         Figure(_png_bytes(), caption="PNG bytes"),
                         Figure(_SVG, caption="SVG text")],
                notes=["Terminal set changed to |z_i| <= 0.1 (erratum 5)."],
                logs=["step 0: hold=3\nstep 3: hold=2"]),
        Section("Raw rows", tables=[rows]),
    ]
    plt.close(fig)
    return sections


def test_report_structure_and_embedded_images(tmp_path):
    """The file parses with balanced tags and embeds every image as decodable data."""
    out = build_report(_demo_sections(), tmp_path / "r" / "report.html", title="Demo report",
                       metadata={"seed": 7, "parameters": {"N": 10, "solver": "exact"}})
    w = _walk(out)
    assert w.errors == []
    assert w.stack == []
    assert len(w.imgs) == 3
    kinds = []
    for img in w.imgs:
        m = re.fullmatch(r"data:(image/png|image/svg\+xml);base64,([A-Za-z0-9+/=]+)", img["src"])
        assert m, img["src"][:60]
        data = base64.b64decode(m.group(2), validate=True)
        kinds.append(m.group(1))
        if m.group(1) == "image/png":
            assert data.startswith(b"\x89PNG\r\n\x1a\n")
        else:
            assert data.decode() == _SVG
        assert img["alt"]
    assert kinds == ["image/png", "image/png", "image/svg+xml"]
    text = " ".join(w.text)
    assert RECONSTRUCTION_NOTICE in text
    assert "3.142" in text and "Campaign metrics" in text and "step 3: hold=2" in text
    assert metadata.version("numpy") in text and metadata.version("highspy") in text
    assert '"solver": "exact"' in text


def test_report_is_self_contained(tmp_path):
    """No external resource: no link/script tags, only data: or #fragment URLs, a strict CSP."""
    out = build_report(_demo_sections(), tmp_path / "r.html", title="t")
    w = _walk(out)
    assert "script" not in w.tags and "link" not in w.tags
    for name, value in w.attrs:
        if name in {"src", "href"}:
            assert value.startswith(("data:", "#")), value
    assert "default-src 'none'" in out.read_text()


def test_report_escapes_all_text(tmp_path):
    """Markup in titles, paragraphs, cells, notes and metadata is shown as text."""
    evil = '<script>alert("x")</script> & <b>'
    sec = Section(evil, paragraphs=[evil], tables=[[{evil: evil}]], notes=[evil], logs=[evil],
                  figures=[Figure(_png_bytes(), caption=evil)])
    out = build_report([sec], tmp_path / "e.html", title=evil, metadata={evil: evil},
                       notices=[evil])
    html = out.read_text()
    assert "<script>" not in html and "<b>" not in html
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; &lt;b&gt;" in html
    w = _walk(out)
    assert w.errors == []
    assert "script" not in w.tags and "b" not in w.tags


def test_notices_can_be_removed_and_table_cells(tmp_path):
    """An empty notice list removes the box; cells format floats and leave None empty."""
    t = Table([{"a": 1.23456789, "b": None}, {"a": float("inf"), "c": True}],
              float_format=".3f")
    out = build_report([Section("s", tables=[t])], tmp_path / "n.html", title="t", notices=())
    html = out.read_text()
    assert 'id="notice"' not in html
    assert '<td class="num">1.235</td><td></td><td></td>' in html
    assert '<td class="num">inf</td><td></td><td>True</td>' in html


def test_report_rejects_bad_input(tmp_path):
    """Malformed content raises InvalidInputError naming the argument."""
    with pytest.raises(InvalidInputError, match="`paragraphs` must be a sequence of str"):
        Section("s", paragraphs="one string")
    with pytest.raises(InvalidInputError, match=r"`notes\[0\]` must be a str"):
        Section("s", notes=[3])
    with pytest.raises(InvalidInputError, match="`title` must be a non-empty str"):
        Section(" ")
    with pytest.raises(InvalidInputError, match=r"`rows\[0\]` of table"):
        Table([[1, 2]])
    with pytest.raises(InvalidInputError, match="`float_format`"):
        Table([], float_format="q")
    with pytest.raises(InvalidInputError, match=r"`sections\[0\]` must be"):
        build_report(["x"], tmp_path / "x.html", title="t")
    with pytest.raises(InvalidInputError, match="`title` must be a non-empty str"):
        build_report([], tmp_path / "x.html", title="")
    with pytest.raises(InvalidInputError, match="neither PNG nor SVG"):
        build_report([Section("s", figures=[b"GIF89a"])], tmp_path / "x.html", title="t")
    with pytest.raises(InvalidInputError, match="`source` must be"):
        build_report([Section("s", figures=[123])], tmp_path / "x.html", title="t")
    assert not (tmp_path / "x.html").exists()


_CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _chromium(tmp_path, *args):
    profile = tmp_path / "profile"
    profile.mkdir(exist_ok=True)
    cmd = [_CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, timeout=120, check=False)


@pytest.mark.browser
@pytest.mark.skipif(_CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
def test_report_renders_in_headless_chromium(tmp_path):
    """Chromium renders the report to a non-blank screenshot and its DOM holds the title."""
    import matplotlib.image as mpimg

    title = "Rendered selftrig report"
    out = build_report(_demo_sections(), tmp_path / "b.html", title=title,
                       metadata={"seed": 1})
    shot = tmp_path / "shot.png"
    res = _chromium(tmp_path, f"--screenshot={shot}", "--window-size=1200,2000", out.as_uri())
    assert res.returncode == 0, res.stderr.decode(errors="replace")[-2000:]
    assert shot.is_file() and shot.stat().st_size > 1000
    img = mpimg.imread(shot)
    assert img.shape[:2] == (2000, 1200)
    pixels = (img[..., :3] * 255).round().astype(np.uint8).reshape(-1, 3)
    packed = (pixels[:, 0].astype(np.uint32) << 16) | (pixels[:, 1].astype(np.uint32) << 8) \
        | pixels[:, 2]
    n_colours = len(np.unique(packed))
    non_white = np.mean(np.any(pixels < 245, axis=1))
    assert n_colours > 100, n_colours
    assert non_white > 0.02, non_white
    # the notice box background (#fff4ce) must be on screen: the notice is visible
    assert np.any(packed == 0xFFF4CE)
    res = _chromium(tmp_path, "--dump-dom", out.as_uri())
    assert res.returncode == 0, res.stderr.decode(errors="replace")[-2000:]
    dom = res.stdout.decode()
    assert f"<title>{title}</title>" in dom and f"<h1>{title}</h1>" in dom
    assert dom.count("<img ") == 3
