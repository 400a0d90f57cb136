# Made by python -m train.benchmark.tuning pick: do not edit by hand.
doc: 'train/benchmark/tuning.py (module doc): the winners of the search of train/benchmarks/tuning.yml'
command: python -m train.benchmark.tuning run --out runs/tuning; python -m train.benchmark.tuning
  pick runs/tuning
criterion: the highest mean over seeds of the final policy's mean return on the tuning
  episodes
seeds: 2
eval_seed: 6000000
tuned:
  ppo:
    takeoff:
      learning_rate: 0.0003
      ent_coef: 0.01
    skim:
      learning_rate: 0.001
      ent_coef: 0.0
  sac:
    takeoff:
      ent_coef: 0.01
      learning_rate: 0.0003
    skim:
      ent_coef: 0.001
      learning_rate: 0.001
  td3:
    takeoff:
      learning_rate: 0.0003
      tau: 0.02
    skim:
      learning_rate: 0.001
      tau: 0.02
trials:
  ppo:
    takeoff:
    - trial: 0
      values: &id001
        learning_rate: 0.0001
        ent_coef: 0.0
      returns:
      - 15.877367602036667
      - 15.694616894217136
      mean: 15.785992248126902
    - trial: 1
      values: &id002
        learning_rate: 0.0001
        ent_coef: 0.01
      returns:
      - 15.739076989288295
      - 15.787480381434461
      mean: 15.763278685361378
    - trial: 2
      values: &id003
        learning_rate: 0.0003
        ent_coef: 0.0
      returns:
      - 16.045117765995244
      - 16.025971606370796
      mean: 16.03554468618302
    - trial: 3
      values: &id004
        learning_rate: 0.0003
        ent_coef: 0.01
      returns:
      - 16.14438532939714
      - 16.090680118149816
      mean: 16.11753272377348
    - trial: 4
      values: &id005
        learning_rate: 0.001
        ent_coef: 0.0
      returns:
      - 16.06862421408096
      - 16.029675878717494
      mean: 16.049150046399227
    - trial: 5
      values: &id006
        learning_rate: 0.001
        ent_coef: 0.01
      returns:
      - 16.081938578328426
      - 16.034705155967274
      mean: 16.05832186714785
    skim:
    - trial: 0
      values: *id001
      returns:
      - 246.43710612372627
      - 246.9452023718608
      mean: 246.69115424779352
    - trial: 1
      values: *id002
      returns:
      - 246.42920090675725
      - 247.09075247789355
      mean: 246.75997669232538
    - trial: 2
      values: *id003
      returns:
      - 247.70148401907602
      - 248.37864286820542
      mean: 248.04006344364072
    - trial: 3
      values: *id004
      returns:
      - 247.92189992678456
      - 247.82354340302356
      mean: 247.87272166490408
    - trial: 4
      values: *id005
      returns:
      - 248.5357841965351
      - 248.03034633294598
      mean: 248.28306526474054
    - trial: 5
      values: *id006
      returns:
      - 248.0322880050483
      - 248.15347694786544
      mean: 248.09288247645685
  sac:
    takeoff:
    - trial: 0
      values: &id007
        ent_coef: auto
        learning_rate: 0.0003
      returns:
      - -25.900702379766543
      - -25.474207698484477
      mean: -25.68745503912551
    - trial: 1
      values: &id008
        ent_coef: auto
        learning_rate: 0.001
      returns:
      - -20.15061725737418
      - -20.18028399823978
      mean: -20.16545062780698
    - trial: 2
      values: &id009
        ent_coef: 0.01
        learning_rate: 0.0003
      returns:
      - 15.910262218052269
      - 15.914024809180724
      mean: 15.912143513616495
    - trial: 3
      values: &id010
        ent_coef: 0.01
        learning_rate: 0.001
      returns:
      - -23.457184992346846
      - -23.6885420232872
      mean: -23.572863507817026
    - trial: 4
      values: &id011
        ent_coef: 0.001
        learning_rate: 0.0003
      returns:
      - -23.552872902830504
      - 16.0003145635643
      mean: -3.776279169633103
    - trial: 5
      values: &id012
        ent_coef: 0.001
        learning_rate: 0.001
      returns:
      - 15.916300352554764
      - -20.721824209457974
      mean: -2.4027619284516053
    skim:
    - trial: 0
      values: *id007
      returns:
      - 225.52394425424842
      - 216.68937357043183
      mean: 221.10665891234012
    - trial: 1
      values: *id008
      returns:
      - 230.65296167560206
      - 240.6368035259535
      mean: 235.64488260077778
    - trial: 2
      values: *id009
      returns:
      - 200.20645532765764
      - 198.783675884576
      mean: 199.49506560611684
    - trial: 3
      values: *id010
      returns:
      - 203.31736204928959
      - 202.58992329673595
      mean: 202.95364267301278
    - trial: 4
      values: *id011
      returns:
      - 221.73396920652146
      - 240.92334218832872
      mean: 231.3286556974251
    - trial: 5
      values: *id012
      returns:
      - 238.96492336972122
      - 240.4328338186675
      mean: 239.69887859419435
  td3:
    takeoff:
    - trial: 0
      values: &id013
        learning_rate: 0.0003
        tau: 0.005
      returns:
      - -20.000001651748743
      - -20.00021086821633
      mean: -20.000106259982537
    - trial: 1
      values: &id014
        learning_rate: 0.0003
        tau: 0.02
      returns:
      - 15.868051928744062
      - 9.278517284020127
      mean: 12.573284606382096
    - trial: 2
      values: &id015
        learning_rate: 0.001
        tau: 0.005
      returns:
      - -20.00000425174769
      - 15.92226199606324
      mean: -2.038871127842225
    - trial: 3
      values: &id016
        learning_rate: 0.001
        tau: 0.02
      returns:
      - -20.00000059607798
      - 13.187438063917293
      mean: -3.4062812660803443
    - trial: 4
      values: &id017
        learning_rate: 0.003
        tau: 0.005
      returns:
      - -20.00000000000001
      - -20.00000000000001
      mean: -20.00000000000001
    - trial: 5
      values: &id018
        learning_rate: 0.003
        tau: 0.02
      returns:
      - -20.000021116921133
      - -20.00000000000001
      mean: -20.000010558460573
    skim:
    - trial: 0
      values: *id013
      returns:
      - 248.50506155122287
      - 246.4853503476495
      mean: 247.49520594943618
    - trial: 1
      values: *id014
      returns:
      - 247.43456600353528
      - 244.8223788385654
      mean: 246.12847242105033
    - trial: 2
      values: *id015
      returns:
      - 247.44536760356226
      - 248.56583261688291
      mean: 248.0056001102226
    - trial: 3
      values: *id016
      returns:
      - 248.50197493309003
      - 247.73036742022927
      mean: 248.11617117665963
    - trial: 4
      values: *id017
      returns:
      - 244.3257846870512
      - 246.98796213194964
      mean: 245.6568734095004
    - trial: 5
      values: *id018
      returns:
      - 247.91987221217443
      - 244.08052711180014
      mean: 246.00019966198727
