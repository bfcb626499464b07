controller: objective
decides_with_rom: true
iteration: '3'
model_variant: iteration2
