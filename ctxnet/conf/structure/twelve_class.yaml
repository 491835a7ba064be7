# SYNTHETIC 12-class structure (not from the paper): a stress test for the optimisers at the
# practical upper bound of pattern-recognition class counts (C = 12, 12! = 479,001,600
# permutations).  Used by benchmarks/optimisers.py; class names are placeholders.
# Layout: see conf/structure/signalset3.yaml.
name: twelve_class
description: >-
  Synthetic 12-class, 24-movement structure with nested boxes (benchmark only, not a
  recorded signalset).
problem: 2
classes: [phantom 1, phantom 2, phantom 3, phantom 4, phantom 5, phantom 6, phantom 7,
          phantom 8, phantom 9, phantom 10, phantom 11, phantom 12]
primary: [power grip, precision grip, lateral grip, hook grip, spherical grip,
          cylindrical grip, tripod grip, key grip, mouse grip, platform grip, oblique grip,
          finger point]
secondary: [supination, pronation, wrist flexion, wrist extension, ulnar deviation,
            radial deviation, thumb flexion, thumb extension, index finger flexion,
            ring finger flexion, little finger flexion, finger spread]
boxes:
  cylindrical:
    opened_by: cylindrical grip
    interior: [supination, pronation, wrist flexion]
  cyl_pronation:
    opened_by: pronation
    parent: cylindrical
    interior: [ulnar deviation, radial deviation]
  key:
    opened_by: key grip
    interior: [supination, pronation]
  mouse:
    opened_by: mouse grip
    interior: [index finger flexion, ring finger flexion, thumb flexion]
  mouse_thumb:
    opened_by: thumb flexion
    parent: mouse
    interior: [little finger flexion, thumb extension]
  spherical:
    opened_by: spherical grip
    interior: [wrist flexion, wrist extension, ulnar deviation]
  power:
    opened_by: power grip
    interior: [wrist extension, finger spread]
  hook:
    opened_by: hook grip
    interior: [wrist flexion, wrist extension]
  hook_extension:
    opened_by: wrist extension
    parent: hook
    interior: [supination, little finger flexion]
  precision:
    opened_by: precision grip
    interior: [thumb flexion, thumb extension, index finger flexion]
