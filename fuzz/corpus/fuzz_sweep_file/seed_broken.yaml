seed: [1
parameters: {a: *b}
