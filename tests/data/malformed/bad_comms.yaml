grid: {width: 10, height: 10}
vehicles: [{start: [1, 1]}]
prior: {peaks: [{centre: [5, 5], height: 1}]}
targets: [{cell: [2, 2]}]
comms: {range: .nan, loss: 2, gilbert_elliott: {p_good_to_bad: 0, p_bad_to_good: 0}}
