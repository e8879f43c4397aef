"""The lexicon over the installed WordNet, built once for the folder (loading WordNet takes
seconds; every test reads the same lexicon)."""

from __future__ import annotations

import pytest

from vlgrasp.language.lexicon import build_lexicon
from vlgrasp.language.wordnet_source import WordNetUnavailable


@pytest.fixture(scope="session")
def lexicon():
    try:
        return build_lexicon()
    except WordNetUnavailable as e:  # `make install` could not apt-get it (not root, no apt)
        pytest.skip(str(e))
