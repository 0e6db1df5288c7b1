grid: {width: -5, height: 1.5}
vehicles: [{start: [1, 1]}]
prior: {peaks: [{centre: [1, 1], height: 1}]}
targets: [{cell: [2, 2]}]
