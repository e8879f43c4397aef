"""Distributed Correspondence Graph grounders (001, 003).

`symbols` (γ), `scene` (object groundings: known / unknown, perceived / hypothetical),
`space` (Γ^i per phrase), `geometry` and `features` (binary features), `model` (log-linear
factor), `training` (L-BFGS + L2, gradient check), `inference` (beam search), `grounder`
(answers with confidence), `corpus` / `learn` (annotated corpora → factors → weights),
`upup` (DCG-UPUP-Away), `corrections` (003), `build` (the shipped, cached grounders).
"""
