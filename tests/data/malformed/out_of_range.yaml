grid: {width: 10, height: 10}
vehicles: [{start: [11, 1], heading: 30}]
prior: {peaks: [{centre: [0, 1], height: -1}]}
targets: [{cell: [2, 2], priority: 0, peak: 5}]
