# Signalset 1 of the paper (able-bodied subject with an immobilised hand, 8 classes) - the
# running example with a mouse grip inside a pronation context (Fig. "UR" of the paper).
# RECONSTRUCTION: the figure is missing from our copy of the paper; the boxes below are
# rebuilt from its text.  Check: 13,152 of the 8! = 40,320 permutations are feasible, the
# case in which the paper turns to the evolutionary algorithm.
# Layout: see conf/structure/signalset3.yaml.
name: signalset1
description: >-
  Signalset 1 (8 classes, 16 movements); reconstructed from the paper's text, figure missing.
problem: 2
classes: [wrist flexion, wrist extension, ulnar deviation, radial deviation,
          index+middle flexion, index+middle extension, ring+little flexion,
          ring+little extension]
primary: [pronation, supination, oblique grip, hook grip, spherical grip, cylindrical grip,
          precision grip, key grip]
secondary: [wrist flexion, wrist extension, index finger flexion, ring finger flexion,
            finger point, mouse grip, lateral grip, platform grip]
boxes:
  pronation:
    opened_by: pronation
    interior: [mouse grip, finger point]
  pron_mouse:
    opened_by: mouse grip
    parent: pronation
    interior: [index finger flexion, ring finger flexion]
  supination:
    opened_by: supination
    interior: [platform grip, lateral grip]
  cylindrical:
    opened_by: cylindrical grip
    interior: [wrist flexion, wrist extension]
  key:
    opened_by: key grip
    interior: [wrist flexion, wrist extension]
