# The frame of frame_hinges.py in OpenSees Tcl (the import's Tcl subset: set, expr, for,
# foreach, if, procedure-free).  Rayleigh coefficients given (the Tcl import does not run
# OpenSees, so no eigen).
wipe
model basic -ndm 2 -ndf 3
set H 3.5; set L 6.0; set nst 3; set nbay 2
set m 2.0e4; set J 50.0
set E 200e9
set Ac 1.5e-2; set Ic 5.0e-4
set Ab 1.0e-2; set Ib 3.5e-4
for {set fl 0} {$fl <= $nst} {incr fl} {
  for {set ln 0} {$ln <= $nbay} {incr ln} {
    set t [expr 100*$fl + $ln + 1]
    node $t [expr $ln*$L] [expr $fl*$H]
    if {$fl == 0} {
      fix $t 1 1 1
    } else {
      mass $t $m $m $J
    }
  }
}
geomTransf PDelta 1
geomTransf Linear 2
set My [expr 0.6*345e6*$Ib/0.2]
uniaxialMaterial Steel01 1 $My [expr 20*6*$E*$Ib/$L] 0.02
set et 1
for {set fl 1} {$fl <= $nst} {incr fl} {
  for {set ln 0} {$ln <= $nbay} {incr ln} {
    element elasticBeamColumn $et [expr 100*($fl-1) + $ln + 1] [expr 100*$fl + $ln + 1] $Ac $E $Ic 1
    incr et
  }
}
for {set fl 1} {$fl <= $nst} {incr fl} {
  for {set b 0} {$b < $nbay} {incr b} {
    set hs {}
    foreach side {1 2} {
      set cn [expr 100*$fl + $b + $side]
      set hn [expr 1000 + 10*$cn + $side]
      node $hn [expr ($b + $side - 1)*$L] [expr $fl*$H]
      mass $hn 0.0 0.0 [expr $J/10]
      equalDOF $cn $hn 1 2
      element zeroLength $et $cn $hn -mat 1 -dir 3
      incr et
      set h$side $hn
    }
    element elasticBeamColumn $et $h1 $h2 $Ab $E $Ib 2
    incr et
  }
}
rayleigh 0.21 0.0 0.0021 0.0
timeSeries Constant 2
pattern Plain 2 2 {
  for {set fl 1} {$fl <= $nst} {incr fl} {
    foreach ln {0 1 2} { load [expr 100*$fl + $ln + 1] 0.0 -3.0e5 0.0 }
  }
}
timeSeries Path 1 -dt 0.01 -filePath elcentro_g.txt -factor 9.80665
pattern UniformExcitation 1 1 -accel 1
recorder Node -file roof.out -time -node 301 -dof 1 disp
constraints Transformation
numberer Plain
system FullGeneral
algorithm Linear
integrator KRAlphaExplicit 0.8
analysis Transient
analyze 800 0.01
