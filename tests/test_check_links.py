"""docs/check_links.py on small sites: what it counts as broken, and what it lets through."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "check_links.py"


def _site(tmp_path: Path, body: str) -> Path:
    site = tmp_path / "html"
    (site / "sub").mkdir(parents=True)
    (site / "index.html").write_text(f"<html><body>{body}</body></html>")
    (site / "sub" / "page.html").write_text('<html><body><h2 id="here">x</h2></body></html>')
    return site


def _check(site: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(SCRIPT), str(site)], capture_output=True,
                          text=True, check=False, timeout=60)


def test_a_site_whose_links_resolve_passes(tmp_path: Path) -> None:
    """Files, anchors, a folder's index, a link out and mailto: all fine, exit 0."""
    site = _site(tmp_path, '<a href="sub/page.html#here">a</a><a href="sub/">b</a>'
                           '<a href="#top">c</a><a href="https://example.org/x">d</a>'
                           '<a href="mailto:a@b.c">e</a>')
    (site / "sub" / "index.html").write_text("<html></html>")
    done = _check(site)
    assert done.returncode == 0, done.stdout
    assert done.stdout.strip().endswith("5 links checked in " + str(site) + ", 0 broken")


@pytest.mark.parametrize(("body", "why"), [
    ('<a href="sub/gone.html">x</a>', "no such file"),
    ('<a href="sub/page.html#elsewhere">x</a>', "no anchor #elsewhere in sub/page.html"),
    ('<script src="https://cdn.example.org/mathjax.js"></script>',
     "loaded from the network (the site must work offline)"),
    ('<img src="../outside.png">', "no such file"),
])
def test_a_broken_link_is_named_and_exits_1(tmp_path: Path, body: str, why: str) -> None:
    """A missing file, a missing anchor or a remote asset: the page, line, URL and why."""
    done = _check(_site(tmp_path, body))
    assert done.returncode == 1
    assert done.stdout.splitlines()[0].startswith("index.html:1: <")
    assert done.stdout.splitlines()[0].endswith(why)


def test_a_folder_without_a_site_is_refused(tmp_path: Path) -> None:
    """No index.html: exit 2 and one line saying to build the site first."""
    done = _check(tmp_path)
    assert done.returncode == 2
    assert "has no index.html: build the site first" in done.stderr
