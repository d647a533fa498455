image: ../data/maps/tiny.pgm
resolution: -0.5
origin: [0, 0, 0]
