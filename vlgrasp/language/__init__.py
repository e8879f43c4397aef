"""What every resolver reads of an utterance: typed text cleaned into sentences, the phrase grammar
and its parser, constructions, colour names, and reference semantics."""
