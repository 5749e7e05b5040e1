# Billion laughs inside the schema: 9 levels of 9 aliases, each anchored
# on a valid section key (9^9 leaves if expanded naively).
plant:
  shank: &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
  passive: &l1 [*l0,*l0,*l0,*l0,*l0,*l0,*l0,*l0,*l0]
  muscle: &l2 [*l1,*l1,*l1,*l1,*l1,*l1,*l1,*l1,*l1]
  stimulator: &l3 [*l2,*l2,*l2,*l2,*l2,*l2,*l2,*l2,*l2]
controller:
  reference: &l4 [*l3,*l3,*l3,*l3,*l3,*l3,*l3,*l3,*l3]
  robot_pid: &l5 [*l4,*l4,*l4,*l4,*l4,*l4,*l4,*l4,*l4]
  fes_pid: &l6 [*l5,*l5,*l5,*l5,*l5,*l5,*l5,*l5,*l5]
  scheduler: &l7 [*l6,*l6,*l6,*l6,*l6,*l6,*l6,*l6,*l6]
  fatigue_observer: &l8 [*l7,*l7,*l7,*l7,*l7,*l7,*l7,*l7,*l7]
