controller: predictive
decides_with_rom: true
iteration: '2026'
model_variant: s1223
