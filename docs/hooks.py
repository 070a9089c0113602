"""MkDocs hook: docstrings are reST (GPy's style); show their cross-reference roles as plain code.

mkdocstrings renders ``:class:`SolarGP``` as ``:class:`` followed by the code ``SolarGP``; this drops
the role prefix, so the API pages read as the docstrings mean.
"""

import re

_ROLE = re.compile(r":(?:py:)?(?:mod|class|func|meth|attr|data|exc|obj|const):<code>~?")


def on_page_content(html, **kwargs):
    """The page's HTML with ``:role:`` prefixes (and Sphinx's ``~`` short-name marks) removed."""
    return _ROLE.sub("<code>", html)
