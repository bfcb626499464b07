controller: predictive
decides_with_rom: true
iteration: s1223
model_variant: s1223
