controller: curvature
decides_with_rom: true
iteration: '2'
model_variant: iteration2
