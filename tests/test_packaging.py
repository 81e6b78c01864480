"""What the PyPI page and the package metadata promise: links that work, extras that are named."""

from __future__ import annotations

import re
from importlib.metadata import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
MKDOCS = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
META = metadata("cospeech")


def setting(name: str) -> str:
    found = re.search(rf"^{name}: (\S+)$", MKDOCS, re.MULTILINE)
    assert found, f"mkdocs.yml has no {name}"
    return found.group(1)


DOCS = setting("site_url")
REPO = setting("repo_url")


def code_blocks(text: str) -> list[str]:
    return re.findall(r"```\w*\n(.*?)```", text, re.DOTALL)


def links(text: str) -> list[str]:
    return re.findall(r"\]\(([^)\s]+)\)", text) + re.findall(r"<(https?://[^>]+)>", text)


def test_the_readme_opens_with_pypi_then_the_checkout_commands():
    first, second = code_blocks(README)[:2]
    assert first.strip() == "pip install cospeech && cospeech demo"
    assert "download.pytorch.org/whl/cpu" in README.split("```")[2]  # the CPU-only torch line
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    test_command = next(line for line in reversed(ci) if "pytest" in line)
    assert second.splitlines() == [
        'pip install torch==2.13.0 && pip install -e ".[dev]" && cospeech demo',
        test_command,
    ]


def test_every_readme_link_is_absolute_and_points_at_something_that_exists():
    found = links(README)
    assert found
    for link in found:
        assert link.startswith("https://"), f"{link}: relative links break on PyPI"
        if link.startswith(DOCS):
            page = link.removeprefix(DOCS).strip("/") or "index"
            assert (ROOT / "docs" / f"{page}.md").is_file(), f"{link}: no docs/{page}.md"
        elif link.startswith(f"{REPO}/blob/main/") or link.startswith(f"{REPO}/tree/main/"):
            path = ROOT / link.removeprefix(REPO).split("/", 3)[3]
            assert path.exists(), f"{link}: no {path.relative_to(ROOT)} in the repository"
        elif link.startswith(REPO):
            assert link.rstrip("/") == REPO, link


def test_project_urls_are_the_docs_site_and_the_repository():
    urls = dict(entry.split(", ", 1) for entry in META.get_all("Project-URL"))
    assert urls["Documentation"] == DOCS
    assert urls["Source"] == REPO
    assert urls["Changelog"] == f"{REPO}/blob/main/CHANGELOG.md"
    assert urls["Issues"] == f"{REPO}/issues"


def test_every_extra_is_listed_with_what_it_adds():
    extras = set(META.get_all("Provides-Extra"))
    assert extras == {"dev", "docs", "onnx", "render", "sphinx", "wandb", "whisper"}
    rows = dict(re.findall(r"^\| `([\w-]+)` \| ([^|]+) \|", README, re.MULTILINE))
    assert set(rows) == extras
    requires = META.get_all("Requires-Dist")
    for extra in extras - {"dev"}:
        marker = re.compile(rf"extra == ['\"]{extra}['\"]")
        needed = [re.split(r"[\s<>=!~;\[]", r)[0] for r in requires if marker.search(r)]
        assert needed, extra
        for package in needed:
            assert package in rows[extra], f"README's row for {extra} leaves out {package}"
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    for extra in extras:
        assert f"`{extra}`" in index, f"docs/index.md does not name the extra {extra}"


def test_a_release_version_has_its_changelog_section():
    version = META["Version"]
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert "\n## [Unreleased]\n" in changelog
    if ".dev" not in version:
        section = rf"^## \[{re.escape(version)}\] - \d{{4}}-\d{{2}}-\d{{2}}$"
        assert re.search(section, changelog, re.MULTILINE), f"CHANGELOG has no {version} section"
        assert f"[{version}]: {REPO}/releases/tag/v{version}" in changelog
