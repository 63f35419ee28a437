"""The shared report layer and progress line (dampfit.common)."""
import base64
import io

import pytest

from dampfit.common import html as H
from dampfit.common.output import OutputExistsError
from dampfit.common.progress import Progress


def test_page_escapes_every_text_and_embeds_the_figures():
    png = b"\x89PNG fake"
    page = H.page("fit <maxwell> & co", [("Tests", H.table([["a<b", 1.5]], ["name", "x & y"])),
                                        ("Warnings", H.notes(["k_s <0"]))], {"loop.png": png})
    assert "fit &lt;maxwell&gt; &amp; co" in page
    assert "<td>a&lt;b</td>" in page and "<th>x &amp; y</th>" in page
    assert "<div class='warn'>k_s &lt;0</div>" in page
    assert base64.b64encode(png).decode() in page
    assert page.startswith("<!doctype html>") and page.rstrip().endswith("</html>")


def test_write_report_refuses_an_existing_page_and_leaves_other_files(tmp_path):
    (tmp_path / "mine.txt").write_text("keep")
    p = H.write_report(tmp_path, "t", [("s", "<p>x</p>")], {"a.png": b"1"})
    assert p == tmp_path / "report.html" and (tmp_path / "a.png").read_bytes() == b"1"
    with pytest.raises(OutputExistsError):
        H.write_report(tmp_path, "t", [], {})
    H.write_report(tmp_path, "t2", [], {}, force=True)
    assert "t2" in p.read_text() and (tmp_path / "mine.txt").read_text() == "keep"
    deep = H.write_report(tmp_path / "x" / "y", "t", [], None)
    assert deep.exists()
    (tmp_path / "file").write_text("")
    with pytest.raises(NotADirectoryError):
        H.write_report(tmp_path / "file", "t", [], None)


def test_progress_line_bar_and_time_left():
    p = Progress("batch", total=10)
    text = p.line(4, detail="1 failed", now=8.0)
    # 4 of 10 in 8 s: 2 s each, 6 left -> 12 s
    assert "[############..................] 4/10" in text
    assert "1 failed" in text and "8 s" in text and "about 12 s left" in text
    assert "evaluations" in Progress("fit").line(7, cost=2.5, now=1.0)


def test_progress_quiet_before_its_delay_and_when_disabled():
    out = io.StringIO()
    p = Progress("fit", stream=out, after_s=60.0)
    p.update(3)
    assert out.getvalue() == ""
    q = Progress("batch", total=2, stream=out, after_s=0.0, enabled=False)
    q.update(1)
    assert out.getvalue() == ""
    r = Progress("batch", total=2, stream=out, after_s=0.0)
    r.update(1)
    assert "batch:" in out.getvalue() and out.getvalue().endswith("\n")  # not a terminal: lines
