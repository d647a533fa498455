image: nowhere.pgm
resolution: 0.5
origin: [0, 0, 0]
