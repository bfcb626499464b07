controller: curvature
decides_with_rom: true
iteration: '1'
model_variant: iteration1
