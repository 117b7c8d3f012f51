urdf: hyq.urdf
base_link: trunk
legs:
  - {name: LF, foot_frame: lf_foot, foot_radius: -1}
  - {name: LF, foot_frame: trunk}
nominal_stance: {LF: [0, 1, 2, 3, 4, 5, 6, 7, 8]}
imus: [{name: x, frame: lf_foot}]
