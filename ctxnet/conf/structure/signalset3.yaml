# Signalset 3 of the paper (9 transradial amputees, Khushaba / Al-Timemy data, 6 classes).
# RECONSTRUCTION: the paper's figure of this structure (Fig. "Signalset 3", panel A) is
# missing from our copy; the boxes below are rebuilt from its text.  Check: Algorithm 1 and a
# brute-force filter of the 6! = 720 permutations both give 160 feasible bindings.
# Layout: classes[i] has primary movement primary[i] (class i, 0-based in the API); each box
# is opened by a movement of its parent (default: the initial box, whose interior is the
# primary movements), closed by the same class, and lists its interior movements.
name: signalset3
description: >-
  Signalset 3 (6 classes, 12 movements); reconstructed from the paper's text, figure missing.
problem: 2
classes: [thumb flexion, index flexion, fine pinch, tripod grip, hook grip, spherical grip]
primary: [mouse grip, hook grip, platform grip, key grip, precision grip, cylindrical grip]
secondary: [supination, pronation, wrist flexion, wrist extension, ring finger flexion,
            index finger flexion]
boxes:
  mouse:
    opened_by: mouse grip
    interior: [index finger flexion, ring finger flexion]
  hook:
    opened_by: hook grip
    interior: [wrist flexion, wrist extension]
  key:
    opened_by: key grip
    interior: [supination, pronation]
  cylindrical:
    opened_by: cylindrical grip
    interior: [supination, pronation]
  cyl_pronation:
    opened_by: pronation
    parent: cylindrical
    interior: [wrist flexion, wrist extension]
