controller: predictive
decides_with_rom: true
iteration: '4'
model_variant: wing
