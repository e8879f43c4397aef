"""How a DCG reads words: the corpus-learned vocabulary (`vocabulary`), inflections and
misspellings (`wordmatch`), the package lexicon behind it (`lexicon_words`) and the MiniLM
similarity fallback (`similarity`)."""
