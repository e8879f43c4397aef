# The table-top catalogue's words and the symbols they name (vlgrasp/language/lexicon.py).
#
# `symbols`: every symbol, "category:value", with
#   wordnet: WordNet 3.0 senses (synset names) of the symbol's own words.  They anchor the open
#            vocabulary: a word outside `words` names the symbol when WordNet places one of its
#            senses on an anchor (the same synset, a hypernym, a similar adjective).  Each anchor
#            must hold one of the symbol's words as a lemma (checked when the database loads),
#            so anchors pick senses of the catalogue's words and never add synonyms.
#   base:    for a comparative / superlative, the plain symbol it grades ("nearest" grades
#            "near"): a word WordNet reads as a graded form of a base symbol's word takes the
#            graded symbol ("closest" -> close = near -> nearest).
# `words`: every word and multi-word phrase of the sources (vlgrasp/tabletop/catalog.py, the
#   synthetic generator's template and rich grammars, the DCG corpora's annotator lexicons,
#   LG-TAP's nouns and phrasings, sim_grasp.corrections.task_terms, the POS grammar) -> all of
#   its readings.  A word with several readings keeps them all; the scene decides.
# Words of the generator's *held-out* grammar are deliberately absent: WordNet must find them.

symbols:
  # -- object types: the catalogue's ten, LG-TAP's containers, the corrections worlds' -------
  type:cube: {wordnet: [cube.n.01, block.n.03, cube.n.05]}
  type:box: {wordnet: [box.n.01, crate.n.01]}
  type:cylinder: {wordnet: [cylinder.n.01, cylinder.n.04, can.n.01, tube.n.01]}
  type:sphere: {wordnet: [sphere.n.05, sphere.n.02, ball.n.03, ball.n.06]}
  type:mug: {wordnet: [mug.n.04, cup.n.01, coffee_cup.n.01]}
  type:duck: {wordnet: [duck.n.01]}
  type:teddy: {wordnet: [teddy.n.01]}
  type:lego: {wordnet: [lego.n.01, brick.n.01]}
  type:jenga: {wordnet: [block.n.01]}
  type:domino: {wordnet: [domino.n.04, tile.n.03]}
  type:bowl: {wordnet: [bowl.n.01, bowl.n.03]}
  type:plate: {wordnet: [plate.n.04]}
  type:banana: {wordnet: [banana.n.02]}
  type:baseball: {wordnet: [baseball.n.02]}
  type:apple: {wordnet: [apple.n.01]}
  type:glass: {wordnet: [glass.n.02]}
  type:teabox: {}
  generic:object: {}  # any type; no anchor: every artefact's hypernyms end in "object"
  # -- colours (catalogue) and the corrections worlds' brown ---------------------------------
  color:red: {wordnet: [red.s.01]}
  color:green: {wordnet: [green.s.01]}
  color:blue: {wordnet: [blue.s.01]}
  color:yellow: {wordnet: [yellow.s.01]}
  color:orange: {wordnet: [orange.s.01]}
  color:purple: {wordnet: [purple.s.01]}
  color:white: {wordnet: [white.a.01]}
  color:black: {wordnet: [black.a.01]}
  color:brown: {wordnet: [brown.s.01]}
  # -- sizes and shapes ----------------------------------------------------------------------
  size:small: {wordnet: [small.a.01]}
  size:large: {wordnet: [large.a.01]}
  shape:square: {wordnet: [square.a.01]}
  shape:irregular: {wordnet: [irregular.a.04]}  # the random shapes (type "unknown")
  # -- absolute places on the table ----------------------------------------------------------
  place:left: {wordnet: [left.a.01]}
  place:right: {wordnet: [right.a.01]}
  place:front: {wordnet: [front.n.01]}
  place:back: {wordnet: [back.a.01, back.s.01]}
  place:middle: {wordnet: [center.s.01, center.n.01]}
  # -- relations to landmarks (semantics.RELATIONS, the annotator's regions, LG-TAP's) -------
  relation:left_of: {}
  relation:right_of: {}
  relation:in_front_of: {}
  relation:behind: {}
  relation:next_to: {wordnet: [near.a.01]}
  relation:between: {}
  relation:above: {wordnet: [above.r.02]}
  relation:around: {}
  relation:on: {}
  relation:was_on: {}
  relation:has: {wordnet: [hold.v.11, contain.v.05]}
  relation:moved: {}
  # -- ordinals and counts -------------------------------------------------------------------
  ordinal:1: {}
  ordinal:2: {}
  ordinal:3: {}
  ordinal:4: {}
  ordinal:5: {}
  ordinal:last: {}
  count:1: {}
  count:2: {}
  count:3: {}
  count:4: {}
  # -- comparatives and superlatives ---------------------------------------------------------
  superlative:left: {base: place:left}
  superlative:right: {base: place:right}
  superlative:front: {base: place:front}
  superlative:back: {base: place:back}
  superlative:near: {base: relation:next_to}
  superlative:far: {}
  superlative:large: {base: size:large}
  superlative:small: {base: size:small}
  comparative:near: {base: relation:next_to}
  comparative:far: {}
  comparative:large: {base: size:large}
  comparative:small: {base: size:small}
  # -- verbs of action -----------------------------------------------------------------------
  action:grasp: {wordnet: [grasp.v.01, pick_up.v.01, catch.v.04, seize.v.01, take.v.04]}
  action:place: {wordnet: [put.v.01]}
  action:reach: {wordnet: [reach.v.01, travel.v.01]}
  # -- corrections (Broad et al.): speed, orientation, stop, keep-away, lowering, parts ------
  correction:velocity_low: {wordnet: [slow.a.01, decelerate.v.01, slow.v.02]}
  correction:velocity_high: {wordnet: [fast.a.01, accelerate.v.01]}
  correction:upright: {wordnet: [upright.s.01, erect.a.01]}
  correction:stop: {wordnet: [stop.v.01]}
  correction:avoid: {wordnet: [avoid.v.01]}
  correction:decrease: {}
  part:handle: {wordnet: [handle.n.01]}
  part:top: {wordnet: [top.n.01, top.n.02]}
  part:side: {wordnet: [side.n.04, side.n.05]}
  part:bottom: {wordnet: [bottom.n.01, bottom.n.02]}
  negation:not: {}

words:
  # object types
  cube: [type:cube]
  square block: [type:cube]
  block: [type:cube, type:jenga]
  box: [type:box]
  crate: [type:box]
  cylinder: [type:cylinder]
  can: [type:cylinder]
  tube: [type:cylinder]
  sphere: [type:sphere]
  ball: [type:sphere, type:baseball]
  mug: [type:mug]
  cup: [type:mug]
  coffee cup: [type:mug]
  duck: [type:duck]
  rubber duck: [type:duck]
  ducky: [type:duck]
  teddy: [type:teddy]
  teddy bear: [type:teddy]
  bear: [type:teddy]
  toy bear: [type:teddy]
  lego: [type:lego]
  lego brick: [type:lego]
  brick: [type:lego]
  jenga: [type:jenga]
  jenga block: [type:jenga]
  wooden block: [type:jenga]
  domino: [type:domino]
  tile: [type:domino]
  bowl: [type:bowl]
  plate: [type:plate]
  banana: [type:banana]
  baseball: [type:baseball]
  apple: [type:apple]
  glass: [type:glass]
  wine glass: [type:glass]
  wine: [type:glass]
  teabox: [type:teabox]
  object: [generic:object]
  thing: [generic:object]
  item: [generic:object]
  piece: [generic:object]
  one: [generic:object, count:1]
  # colours
  red: [color:red]
  green: [color:green]
  blue: [color:blue]
  yellow: [color:yellow]
  orange: [color:orange]
  purple: [color:purple]
  violet: [color:purple]
  white: [color:white]
  black: [color:black]
  brown: [color:brown]
  # sizes and shapes
  small: [size:small]
  little: [size:small]
  tiny: [size:small]
  large: [size:large]
  big: [size:large]
  huge: [size:large]
  square: [shape:square]
  odd-shaped: [shape:irregular]
  irregular: [shape:irregular]
  weird: [shape:irregular]
  weird shape: [shape:irregular]
  # places
  left: [place:left]
  right: [place:right]
  front: [place:front]
  back: [place:back]
  rear: [place:back]
  far: [place:back]
  middle: [place:middle]
  center: [place:middle]
  centre: [place:middle]
  # relations
  left of: [relation:left_of]
  right of: [relation:right_of]
  in front of: [relation:in_front_of]
  behind: [relation:behind]
  at the back of: [relation:behind]
  next to: [relation:next_to]
  beside: [relation:next_to]
  close to: [relation:next_to]
  near: [relation:next_to, place:front]
  close: [relation:next_to]
  between: [relation:between]
  among: [relation:between]
  above: [relation:above]
  over: [relation:above]
  around: [relation:around]
  "on": [relation:on]  # quoted: YAML reads a bare on as true
  onto: [relation:on]
  in: [relation:on]
  was on: [relation:was_on]
  was in: [relation:was_on]
  has: [relation:has]
  contain: [relation:has]
  with: [relation:has]
  moved: [relation:moved]
  used: [relation:moved]
  # ordinals and counts
  first: [ordinal:1]
  second: [ordinal:2]
  third: [ordinal:3]
  fourth: [ordinal:4]
  fifth: [ordinal:5]
  last: [ordinal:last]
  two: [count:2]
  three: [count:3]
  four: [count:4]
  both: [count:2]
  # comparatives and superlatives
  leftmost: [superlative:left]
  rightmost: [superlative:right]
  frontmost: [superlative:front]
  backmost: [superlative:back]
  nearest: [superlative:near]
  farthest: [superlative:far]
  furthest: [superlative:far]
  biggest: [superlative:large]
  largest: [superlative:large]
  smallest: [superlative:small]
  tiniest: [superlative:small]
  closer: [comparative:near]
  farther: [comparative:far]
  further: [comparative:far]
  bigger: [comparative:large]
  larger: [comparative:large]
  smaller: [comparative:small]
  tinier: [comparative:small]
  # verbs of action
  pick: [action:grasp]
  pick up: [action:grasp]
  grasp: [action:grasp]
  grab: [action:grasp]
  get: [action:grasp]
  hand: [action:grasp]
  hand me: [action:grasp]
  give: [action:grasp]
  fetch: [action:grasp]
  lift: [action:grasp]
  select: [action:grasp]
  choose: [action:grasp]
  grip: [action:grasp]
  seize: [action:grasp]
  collect: [action:grasp]
  want: [action:grasp]
  take: [action:grasp, action:place]
  bring: [action:grasp, action:place]
  put: [action:place]
  place: [action:place]
  set: [action:place]
  drop: [action:place, correction:decrease]
  lower: [action:place, correction:decrease]
  carry: [action:place]
  deliver: [action:place]
  move: [action:place, action:reach]
  go: [action:reach]
  navigate: [action:reach]
  drive: [action:reach]
  travel: [action:reach]
  head: [action:reach]
  come: [action:reach]
  approach: [action:reach]
  reach: [action:reach]
  # corrections
  slow: [correction:velocity_low]
  slower: [correction:velocity_low]
  slowly: [correction:velocity_low]
  slow down: [correction:velocity_low]
  carefully: [correction:velocity_low]
  gently: [correction:velocity_low]
  fast: [correction:velocity_high]
  faster: [correction:velocity_high]
  quickly: [correction:velocity_high]
  quicker: [correction:velocity_high]
  quick: [correction:velocity_high]
  speed up: [correction:velocity_high]
  speed: [correction:velocity_high]
  upright: [correction:upright]
  level: [correction:upright]
  straight: [correction:upright]
  vertical: [correction:upright]
  flat: [correction:upright]
  steady: [correction:upright]
  spill: [correction:upright]
  spilling: [correction:upright]
  stop: [correction:stop]
  avoid: [correction:avoid, negation:not]
  away: [correction:avoid]
  keep away: [correction:avoid]
  cut: [correction:decrease]
  decrease: [correction:decrease]
  reduce: [correction:decrease]
  less: [correction:decrease]
  handle: [part:handle]
  top: [part:top, relation:on]
  side: [part:side]
  bottom: [part:bottom]
  not: [negation:not]
  never: [negation:not]
  without: [negation:not]
