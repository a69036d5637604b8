# Writes hand_written_trajectory.json: 1 s rolling at 0.4 m/s turning at 0.2 rad/s,
# 0.4 s of transition, 1 s of flight climbing at 0.5 m/s; 50 Hz setpoints.
import json, math
items=[]; dt=0.02; x=y=yaw=0.0; t=0.0; v=0.4; r=0.2
while t < 1.0-1e-9:
    items.append({"t_s":round(t,4),"mode":"wheel","position_m":[x,y,0.14],"velocity_mps":[v*math.cos(yaw),v*math.sin(yaw),0],"yaw_rad":yaw,"forward_speed_mps":v,"yaw_rate_rad_s":r})
    x+=v/r*(math.sin(yaw+r*dt)-math.sin(yaw)); y+=v/r*(math.cos(yaw)-math.cos(yaw+r*dt)); yaw+=r*dt; t+=dt
te=t+0.4
while t<te-1e-9:
    items.append({"t_s":round(t,4),"mode":"transition","position_m":[x,y,0.14],"velocity_mps":[0,0,0],"yaw_rad":yaw,"forward_speed_mps":0,"yaw_rate_rad_s":0}); t+=dt
ta=t; te=t+1.0
while t<te-1e-9:
    items.append({"t_s":round(t,4),"mode":"air","position_m":[x,y,0.14+0.5*(t-ta)],"velocity_mps":[0,0,0.5],"yaw_rad":yaw,"attitude_wxyz":[math.cos(yaw/2),0,0,math.sin(yaw/2)],"thrust_n":17.65,"body_rates_rad_s":[0,0,0]}); t+=dt
json.dump({"format":"capsule-trajectory","version":1,"robot":"capsulebot","status":"hand-written","duration_s":t,"setpoints":{"rate_hz":50,"items":items}},open("hand_written_trajectory.json","w"),indent=1)
