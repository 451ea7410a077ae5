"""Check the internal links of the built documentation site.

Walks a built HTML site (``docs/_build/html`` unless given), and for every
relative ``href`` or ``src`` checks that the file it names exists and that
its ``#anchor``, when it has one and names an HTML page, is an ``id`` (or an
``<a name>``) in that page. The site must also work offline: a script,
stylesheet, image or frame loaded from ``http(s)://`` counts as broken too
(a link the reader follows to another site does not). Exits 1 listing the
broken ones, 0 with the number of links checked::

    python docs/check_links.py docs/_build/html
"""

from __future__ import annotations

import argparse
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

#: Attributes that hold a URL, by tag; a link to follow is an ``<a href>``, the rest are loaded.
URL_ATTRIBUTES = {
    "a": "href",
    "link": "href",
    "img": "src",
    "script": "src",
    "iframe": "src",
    "source": "src",
    "video": "src",
    "audio": "src",
    "embed": "src",
    "object": "data",
}
#: Fragments a browser resolves without an element of that id.
BUILTIN_FRAGMENTS = {"", "top"}


class _Page(HTMLParser):
    """The anchors a page defines and the URLs it refers to (with their line numbers)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.anchors: set[str] = set()
        self.urls: list[tuple[int, str, str]] = []  # (line, tag, url)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        """Record the element's ``id`` (``name`` for ``<a>``) and the URL it holds."""
        values = {key: value for key, value in attrs if value is not None}
        if "id" in values:
            self.anchors.add(values["id"])
        if tag == "a" and "name" in values:
            self.anchors.add(values["name"])
        key = URL_ATTRIBUTES.get(tag)
        if key and key in values:
            self.urls.append((self.getpos()[0], tag, values[key]))


def _parse(path: Path, cache: dict[Path, _Page]) -> _Page:
    """``path``'s anchors and URLs, parsed once."""
    if path not in cache:
        page = _Page()
        page.feed(path.read_text(encoding="utf-8", errors="replace"))
        page.close()
        cache[path] = page
    return cache[path]


def _check(page_path: Path, tag: str, url: str, root: Path,
           cache: dict[Path, _Page]) -> str | None:
    """Why ``url`` (in ``page_path``) is broken, or None when it is fine."""
    parts = urlsplit(url)
    if parts.scheme in ("http", "https") or url.startswith("//"):
        # A remote asset makes the site depend on the network; a link out is the reader's choice.
        return None if tag == "a" else "loaded from the network (the site must work offline)"
    if parts.scheme or parts.netloc:
        return None  # mailto:, data:, javascript: ...
    target = page_path
    if parts.path:
        target = (page_path.parent / unquote(parts.path)).resolve()
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file():
            return "no such file"
        if root not in target.parents:
            return "outside the site"
    fragment = unquote(parts.fragment)
    if fragment in BUILTIN_FRAGMENTS or target.suffix != ".html":
        return None
    if fragment not in _parse(target, cache).anchors:
        return f"no anchor #{fragment} in {target.relative_to(root)}"
    return None


def check_site(root: Path) -> tuple[int, list[str]]:
    """Check every page under ``root``: the number of URLs checked and the broken ones."""
    root = root.resolve()
    cache: dict[Path, _Page] = {}
    checked, broken = 0, []
    for page_path in sorted(root.rglob("*.html")):
        if "_static" in page_path.relative_to(root).parts:
            continue  # the theme's and MathJax's own files
        for line, tag, url in _parse(page_path, cache).urls:
            checked += 1
            why = _check(page_path, tag, url, root, cache)
            if why:
                broken.append(f"{page_path.relative_to(root)}:{line}: <{tag}> {url}: {why}")
    return checked, broken


def main(argv: list[str] | None = None) -> int:
    """Check the site named on the command line; 1 when a link is broken."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("site", nargs="?", type=Path,
                        default=Path(__file__).resolve().parent / "_build" / "html",
                        help="the built HTML site (default: docs/_build/html)")
    args = parser.parse_args(argv)
    if not (args.site / "index.html").is_file():
        print(f"check_links: {args.site} has no index.html: build the site first",
              file=sys.stderr)
        return 2
    checked, broken = check_site(args.site)
    for line in broken:
        print(line)
    print(f"check_links: {checked} links checked in {args.site}, {len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
