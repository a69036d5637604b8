# Writes flight.json: 4 s rolling (ramp to 0.3 m/s and back), 4 s transition, 5 s of
# flight climbing to 1 m and holding; 50 Hz. For capsule vehicle --backend simulator.
import json, math, sys
# 4 s rolling (0.5 s ramp to 0.3 m/s), 4 s transition standing still, 5 s air: climb to 1 m and hold.
items=[]; dt=0.02; x=0.0; t=0.0; v=0.0
while t < 4.0-1e-9:
    v = 0.3*min(1.0, t/0.5, max(0.0,(3.5-t)/0.5))
    items.append({"t_s":round(t,4),"mode":"wheel","position_m":[x,0,0.14],"velocity_mps":[v,0,0],"yaw_rad":0,"forward_speed_mps":v,"yaw_rate_rad_s":0})
    x+=v*dt; t+=dt
while t < 8.0-1e-9:
    items.append({"t_s":round(t,4),"mode":"transition","position_m":[x,0,0.14],"velocity_mps":[0,0,0],"yaw_rad":0,"forward_speed_mps":0,"yaw_rate_rad_s":0}); t+=dt
ta=t
while t < 13.0-1e-9:
    z=0.17+min(1.0,(t-ta)/2.0)*0.83
    items.append({"t_s":round(t,4),"mode":"air","position_m":[x,0,z],"velocity_mps":[0,0,0.415 if t-ta<2 else 0],"yaw_rad":0,"attitude_wxyz":[1,0,0,0],"thrust_n":17.65,"body_rates_rad_s":[0,0,0]}); t+=dt
json.dump({"format":"capsule-trajectory","version":1,"robot":"capsulebot","status":"hand-written","duration_s":t,"setpoints":{"rate_hz":50,"items":items}},open("flight.json","w"),indent=1)
