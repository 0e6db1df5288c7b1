grid: {width: 100000, height: 100000}
vehicles: [{start: [1, 1]}]
prior: {peaks: [{centre: [5, 5], height: 1}]}
targets: [{cell: [2, 2]}]
k_max: 10
