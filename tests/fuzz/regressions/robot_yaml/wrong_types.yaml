urdf: [a, b]
base_link: {x: 1}
legs: {}
