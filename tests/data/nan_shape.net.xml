<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13T08:41:30.014964+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="urban_track.nod.xml"/>
        <edge-files value="urban_track.edg.xml"/>
        <type-files value="urban_track.typ.xml"/>
    </input>

    <output>
        <precision value="4"/>
        <output-file value="urban_track.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

    <report>
        <xml-validation value="never"/>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.5000" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.0000,0.0000" convBoundary="0.0000,-26.0643,511.7722,28.9357" origBoundary="0.0000,-26.0643,511.7722,28.9357" projParameter="!"/>

    <type id="urban2" priority="3" numLanes="2" speed="11.1100" width="3.5000"/>

    <edge id=":gentle_1_gentle_2_0" function="internal">
        <lane id=":gentle_1_gentle_2_0_0" index="0" speed="11.1100" length="0.2930" width="3.5000" shape="174.4325,1.9872 174.7324,2.0818"/>
        <lane id=":gentle_1_gentle_2_0_1" index="1" speed="11.1100" length="0.2930" width="3.5000" shape="173.4005,5.3316 173.6595,5.4133"/>
    </edge>
    <edge id=":gentle_2_gentle_3_0" function="internal">
        <lane id=":gentle_2_gentle_3_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="196.8811,13.0282 196.8811,13.0282"/>
        <lane id=":gentle_2_gentle_3_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="194.8911,15.9074 194.8911,15.9074"/>
    </edge>
    <edge id=":gentle_3_gentle_4_0" function="internal">
        <lane id=":gentle_3_gentle_4_0_0" index="0" speed="11.1100" length="0.2931" width="3.5000" shape="218.1127,23.5223 218.3719,23.6040"/>
        <lane id=":gentle_3_gentle_4_0_1" index="1" speed="11.1100" length="0.2931" width="3.5000" shape="217.0399,26.8538 217.3398,26.9484"/>
    </edge>
    <edge id=":gentle_4_sharp_1_0" function="internal">
        <lane id=":gentle_4_sharp_1_0_0" index="0" speed="11.1100" length="0.2984" width="3.5000" shape="241.6336,27.1848 241.9212,27.1857"/>
        <lane id=":gentle_4_sharp_1_0_1" index="1" speed="11.1100" length="0.2984" width="3.5000" shape="241.6121,30.6847 241.9212,30.6857"/>
    </edge>
    <edge id=":obstacles_1_obstacles_2_0" function="internal">
        <lane id=":obstacles_1_obstacles_2_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="386.7722,27.1857 386.7722,27.1857"/>
        <lane id=":obstacles_1_obstacles_2_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="386.7722,30.6857 386.7722,30.6857"/>
    </edge>
    <edge id=":obstacles_2_obstacles_3_0" function="internal">
        <lane id=":obstacles_2_obstacles_3_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="411.7722,27.1857 411.7722,27.1857"/>
        <lane id=":obstacles_2_obstacles_3_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="411.7722,30.6857 411.7722,30.6857"/>
    </edge>
    <edge id=":obstacles_3_obstacles_4_0" function="internal">
        <lane id=":obstacles_3_obstacles_4_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="436.7722,27.1857 436.7722,27.1857"/>
        <lane id=":obstacles_3_obstacles_4_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="436.7722,30.6857 436.7722,30.6857"/>
    </edge>
    <edge id=":obstacles_4_obstacles_5_0" function="internal">
        <lane id=":obstacles_4_obstacles_5_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="461.7722,27.1857 461.7722,27.1857"/>
        <lane id=":obstacles_4_obstacles_5_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="461.7722,30.6857 461.7722,30.6857"/>
    </edge>
    <edge id=":obstacles_5_obstacles_6_0" function="internal">
        <lane id=":obstacles_5_obstacles_6_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="486.7722,27.1857 486.7722,27.1857"/>
        <lane id=":obstacles_5_obstacles_6_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="486.7722,30.6857 486.7722,30.6857"/>
    </edge>
    <edge id=":sharp_10_sharp_11_0" function="internal">
        <lane id=":sharp_10_sharp_11_0_0" index="0" speed="11.1100" length="0.2572" width="3.5000" shape="346.6948,27.1824 346.8948,27.1857"/>
        <lane id=":sharp_10_sharp_11_0_1" index="1" speed="11.1100" length="0.2572" width="3.5000" shape="346.5804,30.6802 346.8948,30.6857"/>
    </edge>
    <edge id=":sharp_11_obstacles_1_0" function="internal">
        <lane id=":sharp_11_obstacles_1_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="361.7722,27.1857 361.7722,27.1857"/>
        <lane id=":sharp_11_obstacles_1_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="361.7722,30.6857 361.7722,30.6857"/>
    </edge>
    <edge id=":sharp_1_sharp_2_0" function="internal">
        <lane id=":sharp_1_sharp_2_0_0" index="0" speed="11.1100" length="0.2752" width="3.5000" shape="256.6377,27.1857 256.8700,27.1829"/>
        <lane id=":sharp_1_sharp_2_0_1" index="1" speed="11.1100" length="0.2752" width="3.5000" shape="256.6377,30.6857 256.9558,30.6816"/>
    </edge>
    <edge id=":sharp_2_sharp_3_0" function="internal">
        <lane id=":sharp_2_sharp_3_0_0" index="0" speed="11.1100" length="0.2849" width="3.5000" shape="269.6046,21.9086 269.7454,21.7679"/>
        <lane id=":sharp_2_sharp_3_0_1" index="1" speed="11.1100" length="0.2849" width="3.5000" shape="272.0179,24.4434 272.2800,24.1813"/>
    </edge>
    <edge id=":sharp_3_sharp_4_0" function="internal">
        <lane id=":sharp_3_sharp_4_0_0" index="0" speed="11.1100" length="0.2752" width="3.5000" shape="275.0194,9.0335 275.0222,8.8012"/>
        <lane id=":sharp_3_sharp_4_0_1" index="1" speed="11.1100" length="0.2752" width="3.5000" shape="278.5181,9.1193 278.5222,8.8012"/>
    </edge>
    <edge id=":sharp_4_sharp_5_0" function="internal">
        <lane id=":sharp_4_sharp_5_0_0" index="0" speed="11.1100" length="0.2572" width="3.5000" shape="275.0222,-10.9417 275.0277,-11.2561"/>
        <lane id=":sharp_4_sharp_5_0_1" index="1" speed="11.1100" length="0.2572" width="3.5000" shape="278.5222,-10.9417 278.5255,-11.1417"/>
    </edge>
    <edge id=":sharp_5_sharp_6_0" function="internal">
        <lane id=":sharp_5_sharp_6_0_0" index="0" speed="11.1100" length="0.2572" width="3.5000" shape="291.5805,-27.8088 291.8948,-27.8143"/>
        <lane id=":sharp_5_sharp_6_0_1" index="1" speed="11.1100" length="0.2572" width="3.5000" shape="291.6948,-24.3110 291.8948,-24.3143"/>
    </edge>
    <edge id=":sharp_6_sharp_7_0" function="internal">
        <lane id=":sharp_6_sharp_7_0_0" index="0" speed="11.1100" length="0.2752" width="3.5000" shape="311.6377,-27.8143 311.9558,-27.8102"/>
        <lane id=":sharp_6_sharp_7_0_1" index="1" speed="11.1100" length="0.2752" width="3.5000" shape="311.6377,-24.3143 311.8700,-24.3115"/>
    </edge>
    <edge id=":sharp_7_sharp_8_0" function="internal">
        <lane id=":sharp_7_sharp_8_0_0" index="0" speed="11.1100" length="0.2853" width="3.5000" shape="327.0176,-21.5723 327.2802,-21.3098"/>
        <lane id=":sharp_7_sharp_8_0_1" index="1" speed="11.1100" length="0.2853" width="3.5000" shape="324.6045,-19.0374 324.7454,-18.8965"/>
    </edge>
    <edge id=":sharp_8_sharp_9_0" function="internal">
        <lane id=":sharp_8_sharp_9_0_0" index="0" speed="11.1100" length="0.2752" width="3.5000" shape="333.5181,-6.2479 333.5222,-5.9298"/>
        <lane id=":sharp_8_sharp_9_0_1" index="1" speed="11.1100" length="0.2752" width="3.5000" shape="330.0194,-6.1621 330.0222,-5.9298"/>
    </edge>
    <edge id=":sharp_9_sharp_10_0" function="internal">
        <lane id=":sharp_9_sharp_10_0_0" index="0" speed="11.1100" length="0.2572" width="3.5000" shape="333.5222,13.8132 333.5255,14.0131"/>
        <lane id=":sharp_9_sharp_10_0_1" index="1" speed="11.1100" length="0.2572" width="3.5000" shape="330.0222,13.8132 330.0277,14.1275"/>
    </edge>
    <edge id=":straight_1_straight_2_0" function="internal">
        <lane id=":straight_1_straight_2_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="25.0000,-1.7500 25.0000,-1.7500"/>
        <lane id=":straight_1_straight_2_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="25.0000,1.7500 25.0000,1.7500"/>
    </edge>
    <edge id=":straight_2_straight_3_0" function="internal">
        <lane id=":straight_2_straight_3_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="50.0000,-1.7500 50.0000,-1.7500"/>
        <lane id=":straight_2_straight_3_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="50.0000,1.7500 50.0000,1.7500"/>
    </edge>
    <edge id=":straight_3_straight_4_0" function="internal">
        <lane id=":straight_3_straight_4_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="75.0000,-1.7500 75.0000,-1.7500"/>
        <lane id=":straight_3_straight_4_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="75.0000,1.7500 75.0000,1.7500"/>
    </edge>
    <edge id=":straight_4_straight_5_0" function="internal">
        <lane id=":straight_4_straight_5_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="100.0000,-1.7500 100.0000,-1.7500"/>
        <lane id=":straight_4_straight_5_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="100.0000,1.7500 100.0000,1.7500"/>
    </edge>
    <edge id=":straight_5_straight_6_0" function="internal">
        <lane id=":straight_5_straight_6_0_0" index="0" speed="11.1100" length="0.1000" width="3.5000" shape="125.0000,-1.7500 125.0000,-1.7500"/>
        <lane id=":straight_5_straight_6_0_1" index="1" speed="11.1100" length="0.1000" width="3.5000" shape="125.0000,1.7500 125.0000,1.7500"/>
    </edge>
    <edge id=":straight_6_gentle_1_0" function="internal">
        <lane id=":straight_6_gentle_1_0_0" index="0" speed="11.1100" length="0.2984" width="3.5000" shape="149.8510,-1.7500 150.1601,-1.7490"/>
        <lane id=":straight_6_gentle_1_0_1" index="1" speed="11.1100" length="0.2984" width="3.5000" shape="149.8510,1.7500 150.1386,1.7509"/>
    </edge>

    <edge id="gentle_1" from="straight_6_gentle_1" to="gentle_1_gentle_2" priority="3" type="urban2" spreadType="center" shape="150.0000,0.0000 150.9774,0.0060 151.9546,0.0239 152.9315,0.0537 153.9080,0.0955 154.8839,0.1492 155.8591,0.2148 156.8334,0.2924 157.8066,0.3818 158.7787,0.4831 159.7495,0.5963 160.7189,0.7213 161.6866,0.8582 162.6526,1.0069 163.6168,1.1674 164.5788,1.3396 165.5387,1.5236 166.4963,1.7193 167.4515,1.9267 168.4040,2.1457 169.3538,2.3763 170.3006,2.6186 171.2445,2.8724 172.1852,3.1377 173.1225,3.4144 174.0565,3.7026">
        <lane id="gentle_1_0" index="0" speed="11.1100" length="24.1386" width="3.5000" shape="150.1601,-1.7490 150.9988,-1.7439 151.9973,-1.7256 152.9956,-1.6951 153.9935,-1.6524 154.9907,-1.5975 155.9873,-1.5305 156.9829,-1.4512 157.9773,-1.3599 158.9707,-1.2563 159.9627,-1.1407 160.9534,-1.0129 161.9423,-0.8730 162.9294,-0.7211 163.9147,-0.5571 164.8977,-0.3811 165.8786,-0.1931 166.8572,0.0069 167.8332,0.2188 168.8065,0.4426 169.7772,0.6783 170.7447,0.9259 171.7092,1.1852 172.6705,1.4563 173.6282,1.7391 174.4325,1.9872"/>
        <lane id="gentle_1_1" index="1" speed="11.1100" length="24.1386" width="3.5000" shape="150.1386,1.7509 150.9560,1.7559 151.9119,1.7734 152.8674,1.8025 153.8225,1.8434 154.7771,1.8959 155.7309,1.9601 156.6839,2.0360 157.6359,2.1235 158.5867,2.2225 159.5363,2.3333 160.4844,2.4555 161.4309,2.5894 162.3758,2.7349 163.3189,2.8919 164.2599,3.0603 165.1988,3.2403 166.1354,3.4317 167.0698,3.6346 168.0015,3.8488 168.9304,4.0743 169.8565,4.3113 170.7798,4.5596 171.6999,4.8191 172.6168,5.0897 173.4005,5.3316"/>
    </edge>
    <edge id="gentle_2" from="gentle_1_gentle_2" to="gentle_2_gentle_3" priority="3" type="urban2" spreadType="center" shape="174.0565,3.7026 174.9868,4.0022 175.9134,4.3132 176.8361,4.6354 177.7549,4.9689 178.6694,5.3136 179.5797,5.6694 180.4856,6.0363 181.3870,6.4143 182.2836,6.8032 183.1755,7.2031 184.0623,7.6138 184.9441,8.0354 185.8207,8.4677 186.6920,8.9106 187.5577,9.3642 188.4179,9.8283 189.2723,10.3029 190.1209,10.7879 190.9634,11.2832 191.7999,11.7888 192.6301,12.3045 193.4540,12.8304 194.2713,13.3663 195.0821,13.9121 195.8861,14.4678">
        <lane id="gentle_2_0" index="0" speed="11.1100" length="24.2879" width="3.5000" shape="174.7324,2.0818 175.5335,2.3398 176.4803,2.6576 177.4231,2.9868 178.3621,3.3276 179.2966,3.6798 180.2267,4.0434 181.1525,4.4183 182.0736,4.8046 182.9898,5.2020 183.9012,5.6107 184.8075,6.0304 185.7086,6.4612 186.6042,6.9029 187.4946,7.3555 188.3793,7.8191 189.2583,8.2933 190.1314,8.7783 190.9985,9.2739 191.8595,9.7800 192.7142,10.2967 193.5626,10.8236 194.4046,11.3611 195.2397,11.9087 196.0682,12.4664 196.8811,13.0282"/>
        <lane id="gentle_2_1" index="1" speed="11.1100" length="24.2879" width="3.5000" shape="173.6595,5.4133 174.4401,5.6646 175.3465,5.9688 176.2491,6.2840 177.1477,6.6102 178.0422,6.9474 178.9327,7.2954 179.8187,7.6543 180.7004,8.0240 181.5774,8.4044 182.4498,8.7955 183.3171,9.1972 184.1796,9.6096 185.0372,10.0325 185.8894,10.4657 186.7361,10.9093 187.5775,11.3633 188.4132,11.8275 189.2433,12.3019 190.0673,12.7864 190.8856,13.2809 191.6976,13.7854 192.5034,14.2997 193.3029,14.8239 194.0960,15.3578 194.8911,15.9074"/>
    </edge>
    <edge id="gentle_3" from="gentle_2_gentle_3" to="gentle_3_gentle_4" priority="3" type="urban2" spreadType="center" shape="195.8861,14.4678 196.6901,15.0235 197.5009,15.5694 198.3183,16.1053 199.1421,16.6311 199.9723,17.1469 200.8088,17.6525 201.6514,18.1478 202.4999,18.6328 203.3544,19.1074 204.2145,19.5715 205.0803,20.0251 205.9515,20.4680 206.8281,20.9003 207.7099,21.3218 208.5968,21.7326 209.4886,22.1324 210.3853,22.5214 211.2866,22.8994 212.1925,23.2663 213.1028,23.6221 214.0174,23.9668 214.9361,24.3003 215.8588,24.6225 216.7854,24.9334 217.7158,25.2330">
        <lane id="gentle_3_0" index="0" speed="11.1100" length="24.2880" width="3.5000" shape="196.8811,13.0282 197.6763,13.5779 198.4694,14.1118 199.2688,14.6359 200.0746,15.1503 200.8867,15.6548 201.7048,16.1493 202.5290,16.6338 203.3590,17.1082 204.1948,17.5724 205.0361,18.0264 205.8829,18.4700 206.7351,18.9032 207.5925,19.3261 208.4550,19.7384 209.3225,20.1402 210.1948,20.5312 211.0720,20.9117 211.9535,21.2815 212.8395,21.6403 213.7299,21.9883 214.6246,22.3255 215.5231,22.6517 216.4256,22.9668 217.3319,23.2709 218.1127,23.5223"/>
        <lane id="gentle_3_1" index="1" speed="11.1100" length="24.2880" width="3.5000" shape="194.8911,15.9074 195.7039,16.4691 196.5324,17.0270 197.3678,17.5747 198.2096,18.1119 199.0579,18.6390 199.9128,19.1557 200.7738,19.6618 201.6408,20.1574 202.5140,20.6424 203.3929,21.1166 204.2777,21.5802 205.1679,22.0328 206.0637,22.4745 206.9648,22.9052 207.8711,23.3250 208.7824,23.7336 209.6986,24.1311 210.6197,24.5173 211.5455,24.8923 212.4757,25.2559 213.4102,25.6081 214.3491,25.9489 215.2920,26.2782 216.2389,26.5959 217.0399,26.8538"/>
    </edge>
    <edge id="gentle_4" from="gentle_3_gentle_4" to="gentle_4_sharp_1" priority="3" type="urban2" spreadType="center" shape="217.7158,25.2330 218.6497,25.5212 219.5871,25.7980 220.5277,26.0633 221.4716,26.3171 222.4185,26.5593 223.3683,26.7900 224.3208,27.0090 225.2759,27.2164 226.2335,27.4121 227.1934,27.5961 228.1555,27.7683 229.1196,27.9288 230.0856,28.0775 231.0533,28.2143 232.0227,28.3394 232.9935,28.4525 233.9656,28.5539 234.9389,28.6433 235.9132,28.7208 236.8883,28.7865 237.8642,28.8402 238.8407,28.8819 239.8177,28.9118 240.7949,28.9297 241.7722,28.9357">
        <lane id="gentle_4_0" index="0" speed="11.1100" length="24.1385" width="3.5000" shape="218.3719,23.6040 219.1555,23.8459 220.0724,24.1166 220.9924,24.3761 221.9156,24.6244 222.8419,24.8613 223.7709,25.0869 224.7026,25.3011 225.6368,25.5040 226.5734,25.6954 227.5123,25.8754 228.4534,26.0438 229.3964,26.2008 230.3412,26.3463 231.2878,26.4801 232.2359,26.6024 233.1855,26.7131 234.1364,26.8123 235.0883,26.8997 236.0414,26.9755 236.9952,27.0398 237.9496,27.0923 238.9048,27.1331 239.8605,27.1623 240.8163,27.1798 241.6336,27.1848"/>
        <lane id="gentle_4_1" index="1" speed="11.1100" length="24.1385" width="3.5000" shape="217.3398,26.9484 218.1439,27.1965 219.1018,27.4794 220.0630,27.7505 221.0276,28.0098 221.9951,28.2573 222.9657,28.4931 223.9390,28.7169 224.9150,28.9288 225.8936,29.1288 226.8745,29.3168 227.8576,29.4928 228.8428,29.6568 229.8300,29.8087 230.8188,29.9485 231.8095,30.0764 232.8015,30.1919 233.7948,30.2955 234.7895,30.3869 235.7850,30.4661 236.7814,30.5332 237.7788,30.5881 238.7766,30.6307 239.7749,30.6613 240.7735,30.6796 241.6121,30.6847"/>
    </edge>
    <edge id="obstacles_1" from="sharp_11_obstacles_1" to="obstacles_1_obstacles_2" priority="3" type="urban2" spreadType="center">
        <lane id="obstacles_1_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="361.7722,27.1857 386.7722,27.1857"/>
        <lane id="obstacles_1_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="361.7722,30.6857 386.7722,30.6857"/>
    </edge>
    <edge id="obstacles_2" from="obstacles_1_obstacles_2" to="obstacles_2_obstacles_3" priority="3" type="urban2" spreadType="center">
        <lane id="obstacles_2_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="386.7722,27.1857 411.7722,27.1857"/>
        <lane id="obstacles_2_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="386.7722,30.6857 411.7722,30.6857"/>
    </edge>
    <edge id="obstacles_3" from="obstacles_2_obstacles_3" to="obstacles_3_obstacles_4" priority="3" type="urban2" spreadType="center">
        <lane id="obstacles_3_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="411.7722,27.1857 436.7722,27.1857"/>
        <lane id="obstacles_3_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="411.7722,30.6857 436.7722,30.6857"/>
    </edge>
    <edge id="obstacles_4" from="obstacles_3_obstacles_4" to="obstacles_4_obstacles_5" priority="3" type="urban2" spreadType="center">
        <lane id="obstacles_4_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="436.7722,27.1857 461.7722,27.1857"/>
        <lane id="obstacles_4_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="436.7722,30.6857 461.7722,30.6857"/>
    </edge>
    <edge id="obstacles_5" from="obstacles_4_obstacles_5" to="obstacles_5_obstacles_6" priority="3" type="urban2" spreadType="center">
        <lane id="obstacles_5_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="461.7722,27.1857 486.7722,27.1857"/>
        <lane id="obstacles_5_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="461.7722,30.6857 486.7722,30.6857"/>
    </edge>
    <edge id="obstacles_6" from="obstacles_5_obstacles_6" to="finish" priority="3" type="urban2" spreadType="center">
        <lane id="obstacles_6_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="486.7722,27.1857 511.7722,27.1857"/>
        <lane id="obstacles_6_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="486.7722,30.6857 511.7722,30.6857"/>
    </edge>
    <edge id="sharp_1" from="gentle_4_sharp_1" to="sharp_1_sharp_2" priority="3" type="urban2" spreadType="center">
        <lane id="sharp_1_0" index="0" speed="11.1100" length="14.7165" width="3.5000" shape="241.9212,27.1857 256.6377,27.1857"/>
        <lane id="sharp_1_1" index="1" speed="11.1100" length="14.7165" width="3.5000" shape="241.9212,30.6857 256.6377,30.6857"/>
    </edge>
    <edge id="sharp_10" from="sharp_9_sharp_10" to="sharp_10_sharp_11" priority="3" type="urban2" spreadType="center" shape="331.7722,13.9357 331.8043,14.9167 331.9006,15.8936 332.0605,16.8620 332.2833,17.8180 332.5683,18.7573 332.9140,19.6759 333.3191,20.5700 333.7818,21.4357 334.3002,22.2692 334.8719,23.0671 335.4946,23.8259 336.1656,24.5423 336.8820,25.2133 337.6408,25.8360 338.4387,26.4077 339.2722,26.9261 340.1379,27.3888 341.0320,27.7939 341.9506,28.1396 342.8899,28.4246 343.8459,28.6475 344.8143,28.8073 345.7912,28.9036 346.7722,28.9357">
        <lane id="sharp_10_0" index="0" speed="11.1100" length="23.2884" width="3.5000" shape="333.5255,14.0131 333.5505,14.8022 333.6356,15.6651 333.7769,16.5207 333.9737,17.3651 334.2254,18.1948 334.5308,19.0062 334.8886,19.7960 335.2973,20.5607 335.7553,21.2969 336.2603,22.0018 336.8103,22.6721 337.4030,23.3049 338.0358,23.8976 338.7061,24.4476 339.4110,24.9526 340.1472,25.4106 340.9119,25.8193 341.7017,26.1771 342.5131,26.4825 343.3429,26.7342 344.1872,26.9311 345.0427,27.0723 345.9057,27.1574 346.6948,27.1824"/>
        <lane id="sharp_10_1" index="1" speed="11.1100" length="23.2884" width="3.5000" shape="330.0277,14.1275 330.0581,15.0312 330.1656,16.1221 330.3441,17.2033 330.5929,18.2709 330.9112,19.3198 331.2972,20.3456 331.7496,21.3440 332.2663,22.3107 332.8451,23.2415 333.4835,24.1324 334.1789,24.9797 334.9282,25.7797 335.7282,26.5290 336.5755,27.2244 337.4664,27.8628 338.3972,28.4416 339.3639,28.9583 340.3623,29.4107 341.3881,29.7967 342.4369,30.1150 343.5046,30.3639 344.5859,30.5423 345.6767,30.6498 346.5804,30.6802"/>
    </edge>
    <edge id="sharp_11" from="sharp_10_sharp_11" to="sharp_11_obstacles_1" priority="3" type="urban2" spreadType="center">
        <lane id="sharp_11_0" index="0" speed="11.1100" length="14.8774" width="3.5000" shape="346.8948,27.1857 361.7722,27.1857"/>
        <lane id="sharp_11_1" index="1" speed="11.1100" length="14.8774" width="3.5000" shape="346.8948,30.6857 361.7722,30.6857"/>
    </edge>
    <edge id="sharp_2" from="sharp_1_sharp_2" to="sharp_2_sharp_3" priority="3" type="urban2" spreadType="center" shape="256.7722,28.9357 257.7536,28.9116 258.7326,28.8394 259.7068,28.7192 260.6740,28.5514 261.6318,28.3363 262.5779,28.0745 263.5100,27.7666 264.4259,27.4133 265.3233,27.0155 266.2002,26.5741 267.0543,26.0902 267.8836,25.5651 268.6862,24.9998 269.4601,24.3959 270.2034,23.7547 270.9144,23.0778">
        <lane id="sharp_2_0" index="0" speed="11.1100" length="15.4233" width="3.5000" shape="256.8700,27.1829 257.6677,27.1637 258.5610,27.0978 259.4500,26.9881 260.3326,26.8350 261.2066,26.6387 262.0699,26.3998 262.9205,26.1189 263.7562,25.7965 264.5751,25.4335 265.3752,25.0308 266.1546,24.5892 266.9114,24.1100 267.6437,23.5942 268.3499,23.0431 269.0282,22.4580 269.6046,21.9086"/>
        <lane id="sharp_2_1" index="1" speed="11.1100" length="15.4233" width="3.5000" shape="256.9558,30.6816 257.8395,30.6595 258.9042,30.5810 259.9636,30.4503 261.0154,30.2678 262.0570,30.0339 263.0859,29.7492 264.0995,29.4143 265.0956,29.0301 266.0715,28.5975 267.0252,28.1174 267.9540,27.5912 268.8558,27.0202 269.7287,26.4054 270.5703,25.7487 271.3786,25.0514 272.0179,24.4434"/>
    </edge>
    <edge id="sharp_3" from="sharp_2_sharp_3" to="sharp_3_sharp_4" priority="3" type="urban2" spreadType="center" shape="270.9144,23.0778 271.5913,22.3669 272.2324,21.6235 272.8364,20.8497 273.4016,20.0471 273.9268,19.2177 274.4107,18.3636 274.8520,17.4868 275.2498,16.5893 275.6031,15.6735 275.9110,14.7414 276.1729,13.7953 276.3879,12.8375 276.5558,11.8703 276.6759,10.8960 276.7481,9.9170 276.7722,8.9357">
        <lane id="sharp_3_0" index="0" speed="11.1100" length="15.4231" width="3.5000" shape="269.7454,21.7679 270.2946,21.1917 270.8796,20.5133 271.4308,19.8072 271.9465,19.0749 272.4258,18.3180 272.8673,17.5386 273.2700,16.7386 273.6330,15.9196 273.9554,15.0839 274.2364,14.2334 274.4753,13.3701 274.6715,12.4961 274.8247,11.6135 274.9343,10.7245 275.0002,9.8311 275.0194,9.0335"/>
        <lane id="sharp_3_1" index="1" speed="11.1100" length="15.4231" width="3.5000" shape="272.2800,24.1813 272.8880,23.5421 273.5852,22.7337 274.2420,21.8922 274.8567,21.0193 275.4278,20.1174 275.9541,19.1886 276.4340,18.2350 276.8666,17.2590 277.2508,16.2631 277.5856,15.2494 277.8705,14.2205 278.1043,13.1789 278.2869,12.1271 278.4175,11.0675 278.4960,10.0029 278.5181,9.1193"/>
    </edge>
    <edge id="sharp_4" from="sharp_3_sharp_4" to="sharp_4_sharp_5" priority="3" type="urban2" spreadType="center">
        <lane id="sharp_4_0" index="0" speed="11.1100" length="19.7429" width="3.5000" shape="275.0222,8.8012 275.0222,-10.9417"/>
        <lane id="sharp_4_1" index="1" speed="11.1100" length="19.7429" width="3.5000" shape="278.5222,8.8012 278.5222,-10.9417"/>
    </edge>
    <edge id="sharp_5" from="sharp_4_sharp_5" to="sharp_5_sharp_6" priority="3" type="urban2" spreadType="center" shape="276.7722,-11.0643 276.8043,-12.0454 276.9006,-13.0222 277.0605,-13.9907 277.2833,-14.9466 277.5683,-15.8859 277.9140,-16.8046 278.3191,-17.6987 278.7818,-18.5643 279.3002,-19.3979 279.8719,-20.1957 280.4946,-20.9545 281.1656,-21.6709 281.8820,-22.3419 282.6408,-22.9646 283.4387,-23.5364 284.2722,-24.0547 285.1379,-24.5174 286.0320,-24.9225 286.9506,-25.2683 287.8899,-25.5532 288.8459,-25.7761 289.8143,-25.9360 290.7912,-26.0322 291.7722,-26.0643">
        <lane id="sharp_5_0" index="0" speed="11.1100" length="23.2884" width="3.5000" shape="275.0277,-11.2561 275.0581,-12.1599 275.1656,-13.2507 275.3441,-14.3320 275.5929,-15.3995 275.9112,-16.4484 276.2972,-17.4742 276.7496,-18.4727 277.2663,-19.4393 277.8451,-20.3702 278.4835,-21.2610 279.1789,-22.1083 279.9282,-22.9083 280.7282,-23.6576 281.5755,-24.3530 282.4664,-24.9915 283.3972,-25.5703 284.3639,-26.0869 285.3623,-26.5393 286.3881,-26.9254 287.4370,-27.2436 288.5045,-27.4925 289.5859,-27.6710 290.6768,-27.7785 291.5805,-27.8088"/>
        <lane id="sharp_5_1" index="1" speed="11.1100" length="23.2884" width="3.5000" shape="278.5255,-11.1417 278.5505,-11.9309 278.6356,-12.7937 278.7769,-13.6494 278.9737,-14.4937 279.2254,-15.3234 279.5308,-16.1350 279.8886,-16.9247 280.2973,-17.6893 280.7553,-18.4256 281.2603,-19.1304 281.8103,-19.8007 282.4030,-20.4335 283.0358,-21.0262 283.7061,-21.5762 284.4110,-22.0813 285.1472,-22.5391 285.9119,-22.9479 286.7017,-23.3057 287.5131,-23.6112 288.3428,-23.8628 289.1873,-24.0597 290.0427,-24.2010 290.9056,-24.2859 291.6948,-24.3110"/>
    </edge>
    <edge id="sharp_6" from="sharp_5_sharp_6" to="sharp_6_sharp_7" priority="3" type="urban2" spreadType="center">
        <lane id="sharp_6_0" index="0" speed="11.1100" length="19.7429" width="3.5000" shape="291.8948,-27.8143 311.6377,-27.8143"/>
        <lane id="sharp_6_1" index="1" speed="11.1100" length="19.7429" width="3.5000" shape="291.8948,-24.3143 311.6377,-24.3143"/>
    </edge>
    <edge id="sharp_7" from="sharp_6_sharp_7" to="sharp_7_sharp_8" priority="3" type="urban2" spreadType="center" shape="311.7722,-26.0643 312.7536,-26.0402 313.7326,-25.9680 314.7068,-25.8479 315.6740,-25.6800 316.6318,-25.4650 317.5779,-25.2031 318.5100,-24.8952 319.4259,-24.5419 320.3233,-24.1441 321.2002,-23.7028 322.0543,-23.2189 322.8836,-22.6937 323.6862,-22.1285 324.4601,-21.5245 325.2034,-20.8833 325.9144,-20.2065">
        <lane id="sharp_7_0" index="0" speed="11.1100" length="15.4230" width="3.5000" shape="311.9558,-27.8102 312.8395,-27.7881 313.9041,-27.7096 314.9636,-27.5790 316.0154,-27.3964 317.0570,-27.1626 318.0859,-26.8777 319.0995,-26.5429 320.0956,-26.1587 321.0715,-25.7261 322.0251,-25.2462 322.9541,-24.7199 323.8558,-24.1488 324.7287,-23.5341 325.5703,-22.8772 326.3786,-22.1800 327.0176,-21.5723"/>
        <lane id="sharp_7_1" index="1" speed="11.1100" length="15.4230" width="3.5000" shape="311.8700,-24.3115 312.6677,-24.2923 313.5611,-24.2264 314.4500,-24.1168 315.3326,-23.9636 316.2066,-23.7674 317.0699,-23.5285 317.9205,-23.2475 318.7562,-22.9251 319.5751,-22.5621 320.3753,-22.1594 321.1545,-21.7179 321.9114,-21.2386 322.6437,-20.7229 323.3499,-20.1718 324.0282,-19.5866 324.6045,-19.0374"/>
    </edge>
    <edge id="sharp_8" from="sharp_7_sharp_8" to="sharp_8_sharp_9" priority="3" type="urban2" spreadType="center" shape="325.9144,-20.2065 326.5913,-19.4955 327.2324,-18.7522 327.8364,-17.9783 328.4016,-17.1757 328.9268,-16.3464 329.4107,-15.4923 329.8520,-14.6154 330.2498,-13.7180 330.6031,-12.8021 330.9110,-11.8700 331.1729,-10.9239 331.3879,-9.9661 331.5558,-8.9989 331.6759,-8.0247 331.7481,-7.0457 331.7722,-6.0643">
        <lane id="sharp_8_0" index="0" speed="11.1100" length="15.4230" width="3.5000" shape="327.2802,-21.3098 327.8880,-20.6707 328.5852,-19.8624 329.2420,-19.0208 329.8567,-18.1479 330.4278,-17.2462 330.9541,-16.3172 331.4340,-15.3636 331.8666,-14.3877 332.2508,-13.3916 332.5856,-12.3780 332.8705,-11.3491 333.1043,-10.3075 333.2869,-9.2557 333.4175,-8.1962 333.4960,-7.1316 333.5181,-6.2479"/>
        <lane id="sharp_8_1" index="1" speed="11.1100" length="15.4230" width="3.5000" shape="324.7454,-18.8965 325.2946,-18.3203 325.8796,-17.6420 326.4308,-16.9358 326.9465,-16.2035 327.4258,-15.4466 327.8673,-14.6674 328.2700,-13.8672 328.6330,-13.0483 328.9554,-12.2126 329.2364,-11.3620 329.4753,-10.4987 329.6715,-9.6247 329.8247,-8.7421 329.9343,-7.8532 330.0002,-6.9598 330.0194,-6.1621"/>
    </edge>
    <edge id="sharp_9" from="sharp_8_sharp_9" to="sharp_9_sharp_10" priority="3" type="urban2" spreadType="center">
        <lane id="sharp_9_0" index="0" speed="11.1100" length="19.7429" width="3.5000" shape="333.5222,-5.9298 333.5222,13.8132"/>
        <lane id="sharp_9_1" index="1" speed="11.1100" length="19.7429" width="3.5000" shape="330.0222,-5.9298 330.0222,13.8132"/>
    </edge>
    <edge id="straight_1" from="start" to="straight_1_straight_2" priority="3" type="urban2" spreadType="center">
        <lane id="straight_1_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="nan,nan 25.0000,-1.7500"/>
        <lane id="straight_1_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="0.0000,1.7500 25.0000,1.7500"/>
    </edge>
    <edge id="straight_2" from="straight_1_straight_2" to="straight_2_straight_3" priority="3" type="urban2" spreadType="center">
        <lane id="straight_2_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="25.0000,-1.7500 50.0000,-1.7500"/>
        <lane id="straight_2_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="25.0000,1.7500 50.0000,1.7500"/>
    </edge>
    <edge id="straight_3" from="straight_2_straight_3" to="straight_3_straight_4" priority="3" type="urban2" spreadType="center">
        <lane id="straight_3_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="50.0000,-1.7500 75.0000,-1.7500"/>
        <lane id="straight_3_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="50.0000,1.7500 75.0000,1.7500"/>
    </edge>
    <edge id="straight_4" from="straight_3_straight_4" to="straight_4_straight_5" priority="3" type="urban2" spreadType="center">
        <lane id="straight_4_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="75.0000,-1.7500 100.0000,-1.7500"/>
        <lane id="straight_4_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="75.0000,1.7500 100.0000,1.7500"/>
    </edge>
    <edge id="straight_5" from="straight_4_straight_5" to="straight_5_straight_6" priority="3" type="urban2" spreadType="center">
        <lane id="straight_5_0" index="0" speed="11.1100" length="25.0000" width="3.5000" shape="100.0000,-1.7500 125.0000,-1.7500"/>
        <lane id="straight_5_1" index="1" speed="11.1100" length="25.0000" width="3.5000" shape="100.0000,1.7500 125.0000,1.7500"/>
    </edge>
    <edge id="straight_6" from="straight_5_straight_6" to="straight_6_gentle_1" priority="3" type="urban2" spreadType="center">
        <lane id="straight_6_0" index="0" speed="11.1100" length="24.8510" width="3.5000" shape="125.0000,-1.7500 149.8510,-1.7500"/>
        <lane id="straight_6_1" index="1" speed="11.1100" length="24.8510" width="3.5000" shape="125.0000,1.7500 149.8510,1.7500"/>
    </edge>

    <junction id="finish" type="dead_end" x="511.7722" y="28.9357" incLanes="obstacles_6_0 obstacles_6_1" intLanes="" shape="511.7722,25.4357 511.7722,32.4357"/>
    <junction id="gentle_1_gentle_2" type="priority" x="174.0565" y="3.7026" incLanes="gentle_1_0 gentle_1_1" intLanes=":gentle_1_gentle_2_0_0 :gentle_1_gentle_2_0_1" shape="173.1231,7.0790 175.2689,0.4160 174.9485,0.3150 172.8845,7.0038">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="gentle_2_gentle_3" type="priority" x="195.8861" y="14.4678" incLanes="gentle_2_0 gentle_2_1" intLanes=":gentle_2_gentle_3_0_0 :gentle_2_gentle_3_0_1" shape="193.8963,17.3471 197.8763,11.5887 193.8959,17.3469">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="gentle_3_gentle_4" type="priority" x="217.7158" y="25.2330" incLanes="gentle_3_0 gentle_3_1" intLanes=":gentle_3_gentle_4_0_0 :gentle_3_gentle_4_0_1" shape="216.8238,28.6206 218.8879,21.9319 218.6491,21.8566 216.5035,28.5196">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="gentle_4_sharp_1" type="priority" x="241.7722" y="28.9357" incLanes="gentle_4_0 gentle_4_1" intLanes=":gentle_4_sharp_1_0_0 :gentle_4_sharp_1_0_1" shape="241.9212,32.4357 241.9212,25.4357 241.6443,25.4349 241.6014,32.4347">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="obstacles_1_obstacles_2" type="priority" x="386.7722" y="28.9357" incLanes="obstacles_1_0 obstacles_1_1" intLanes=":obstacles_1_obstacles_2_0_0 :obstacles_1_obstacles_2_0_1" shape="386.7722,32.4357 386.7722,25.4357 386.7722,32.4357">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="obstacles_2_obstacles_3" type="priority" x="411.7722" y="28.9357" incLanes="obstacles_2_0 obstacles_2_1" intLanes=":obstacles_2_obstacles_3_0_0 :obstacles_2_obstacles_3_0_1" shape="411.7722,32.4357 411.7722,25.4357 411.7722,32.4357">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="obstacles_3_obstacles_4" type="priority" x="436.7722" y="28.9357" incLanes="obstacles_3_0 obstacles_3_1" intLanes=":obstacles_3_obstacles_4_0_0 :obstacles_3_obstacles_4_0_1" shape="436.7722,32.4357 436.7722,25.4357 436.7722,32.4357">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="obstacles_4_obstacles_5" type="priority" x="461.7722" y="28.9357" incLanes="obstacles_4_0 obstacles_4_1" intLanes=":obstacles_4_obstacles_5_0_0 :obstacles_4_obstacles_5_0_1" shape="461.7722,32.4357 461.7722,25.4357 461.7722,32.4357">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="obstacles_5_obstacles_6" type="priority" x="486.7722" y="28.9357" incLanes="obstacles_5_0 obstacles_5_1" intLanes=":obstacles_5_obstacles_6_0_0 :obstacles_5_obstacles_6_0_1" shape="486.7722,32.4357 486.7722,25.4357 486.7722,32.4357">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_10_sharp_11" type="priority" x="346.7722" y="28.9357" incLanes="sharp_10_0 sharp_10_1" intLanes=":sharp_10_sharp_11_0_0 :sharp_10_sharp_11_0_1" shape="346.8948,32.4357 346.8948,25.4357 346.7520,25.4334 346.5232,32.4292">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_11_obstacles_1" type="priority" x="361.7722" y="28.9357" incLanes="sharp_11_0 sharp_11_1" intLanes=":sharp_11_obstacles_1_0_0 :sharp_11_obstacles_1_0_1" shape="361.7722,32.4357 361.7722,25.4357 361.7722,32.4357">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_1_sharp_2" type="priority" x="256.7722" y="28.9357" incLanes="sharp_1_0 sharp_1_1" intLanes=":sharp_1_sharp_2_0_0 :sharp_1_sharp_2_0_1" shape="256.9988,32.4310 256.8270,25.4335 256.6377,25.4357 256.6377,32.4357">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_2_sharp_3" type="priority" x="270.9144" y="23.0778" incLanes="sharp_2_0 sharp_2_1" intLanes=":sharp_2_sharp_3_0_0 :sharp_2_sharp_3_0_1" shape="273.5473,25.3880 268.4781,20.5612 268.3980,20.6412 273.2245,25.7108">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_3_sharp_4" type="priority" x="276.7722" y="8.9357" incLanes="sharp_3_0 sharp_3_1" intLanes=":sharp_3_sharp_4_0_0 :sharp_3_sharp_4_0_1" shape="280.2722,8.8012 273.2722,8.8012 273.2700,8.9905 280.2675,9.1623">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_4_sharp_5" type="priority" x="276.7722" y="-11.0643" incLanes="sharp_4_0 sharp_4_1" intLanes=":sharp_4_sharp_5_0_0 :sharp_4_sharp_5_0_1" shape="273.2722,-10.9417 280.2722,-10.9417 280.2745,-11.0846 273.2787,-11.3133">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_5_sharp_6" type="priority" x="291.7722" y="-26.0643" incLanes="sharp_5_0 sharp_5_1" intLanes=":sharp_5_sharp_6_0_0 :sharp_5_sharp_6_0_1" shape="291.8948,-22.5643 291.8948,-29.5643 291.5233,-29.5578 291.7520,-22.5620">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_6_sharp_7" type="priority" x="311.7722" y="-26.0643" incLanes="sharp_6_0 sharp_6_1" intLanes=":sharp_6_sharp_7_0_0 :sharp_6_sharp_7_0_1" shape="311.8270,-22.5621 311.9988,-29.5596 311.6377,-29.5643 311.6377,-22.5643">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_7_sharp_8" type="priority" x="325.9144" y="-20.2065" incLanes="sharp_7_0 sharp_7_1" intLanes=":sharp_7_sharp_8_0_0 :sharp_7_sharp_8_0_1" shape="323.4780,-17.6899 328.5476,-22.5164 328.2242,-22.8398 323.3980,-17.7699">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_8_sharp_9" type="priority" x="331.7722" y="-6.0643" incLanes="sharp_8_0 sharp_8_1" intLanes=":sharp_8_sharp_9_0_0 :sharp_8_sharp_9_0_1" shape="328.2722,-5.9298 335.2722,-5.9298 335.2675,-6.2909 328.2700,-6.1191">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="sharp_9_sharp_10" type="priority" x="331.7722" y="13.9357" incLanes="sharp_9_0 sharp_9_1" intLanes=":sharp_9_sharp_10_0_0 :sharp_9_sharp_10_0_1" shape="328.2787,14.1847 335.2745,13.9559 335.2722,13.8132 328.2722,13.8132">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="start" type="dead_end" x="0.0000" y="0.0000" incLanes="" intLanes="" shape="0.0000,3.5000 0.0000,-3.5000"/>
    <junction id="straight_1_straight_2" type="priority" x="25.0000" y="0.0000" incLanes="straight_1_0 straight_1_1" intLanes=":straight_1_straight_2_0_0 :straight_1_straight_2_0_1" shape="25.0000,3.5000 25.0000,-3.5000 25.0000,3.5000">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="straight_2_straight_3" type="priority" x="50.0000" y="0.0000" incLanes="straight_2_0 straight_2_1" intLanes=":straight_2_straight_3_0_0 :straight_2_straight_3_0_1" shape="50.0000,3.5000 50.0000,-3.5000 50.0000,3.5000">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="straight_3_straight_4" type="priority" x="75.0000" y="0.0000" incLanes="straight_3_0 straight_3_1" intLanes=":straight_3_straight_4_0_0 :straight_3_straight_4_0_1" shape="75.0000,3.5000 75.0000,-3.5000 75.0000,3.5000">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="straight_4_straight_5" type="priority" x="100.0000" y="0.0000" incLanes="straight_4_0 straight_4_1" intLanes=":straight_4_straight_5_0_0 :straight_4_straight_5_0_1" shape="100.0000,3.5000 100.0000,-3.5000 100.0000,3.5000">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="straight_5_straight_6" type="priority" x="125.0000" y="0.0000" incLanes="straight_5_0 straight_5_1" intLanes=":straight_5_straight_6_0_0 :straight_5_straight_6_0_1" shape="125.0000,3.5000 125.0000,-3.5000 125.0000,3.5000">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="straight_6_gentle_1" type="priority" x="150.0000" y="0.0000" incLanes="straight_6_0 straight_6_1" intLanes=":straight_6_gentle_1_0_0 :straight_6_gentle_1_0_1" shape="150.1279,3.5008 150.1708,-3.4990 149.8510,-3.5000 149.8510,3.5000">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>

    <connection from="gentle_1" to="gentle_2" fromLane="0" toLane="0" via=":gentle_1_gentle_2_0_0" dir="s" state="M"/>
    <connection from="gentle_1" to="gentle_2" fromLane="1" toLane="1" via=":gentle_1_gentle_2_0_1" dir="s" state="M"/>
    <connection from="gentle_2" to="gentle_3" fromLane="0" toLane="0" via=":gentle_2_gentle_3_0_0" dir="s" state="M"/>
    <connection from="gentle_2" to="gentle_3" fromLane="1" toLane="1" via=":gentle_2_gentle_3_0_1" dir="s" state="M"/>
    <connection from="gentle_3" to="gentle_4" fromLane="0" toLane="0" via=":gentle_3_gentle_4_0_0" dir="s" state="M"/>
    <connection from="gentle_3" to="gentle_4" fromLane="1" toLane="1" via=":gentle_3_gentle_4_0_1" dir="s" state="M"/>
    <connection from="gentle_4" to="sharp_1" fromLane="0" toLane="0" via=":gentle_4_sharp_1_0_0" dir="s" state="M"/>
    <connection from="gentle_4" to="sharp_1" fromLane="1" toLane="1" via=":gentle_4_sharp_1_0_1" dir="s" state="M"/>
    <connection from="obstacles_1" to="obstacles_2" fromLane="0" toLane="0" via=":obstacles_1_obstacles_2_0_0" dir="s" state="M"/>
    <connection from="obstacles_1" to="obstacles_2" fromLane="1" toLane="1" via=":obstacles_1_obstacles_2_0_1" dir="s" state="M"/>
    <connection from="obstacles_2" to="obstacles_3" fromLane="0" toLane="0" via=":obstacles_2_obstacles_3_0_0" dir="s" state="M"/>
    <connection from="obstacles_2" to="obstacles_3" fromLane="1" toLane="1" via=":obstacles_2_obstacles_3_0_1" dir="s" state="M"/>
    <connection from="obstacles_3" to="obstacles_4" fromLane="0" toLane="0" via=":obstacles_3_obstacles_4_0_0" dir="s" state="M"/>
    <connection from="obstacles_3" to="obstacles_4" fromLane="1" toLane="1" via=":obstacles_3_obstacles_4_0_1" dir="s" state="M"/>
    <connection from="obstacles_4" to="obstacles_5" fromLane="0" toLane="0" via=":obstacles_4_obstacles_5_0_0" dir="s" state="M"/>
    <connection from="obstacles_4" to="obstacles_5" fromLane="1" toLane="1" via=":obstacles_4_obstacles_5_0_1" dir="s" state="M"/>
    <connection from="obstacles_5" to="obstacles_6" fromLane="0" toLane="0" via=":obstacles_5_obstacles_6_0_0" dir="s" state="M"/>
    <connection from="obstacles_5" to="obstacles_6" fromLane="1" toLane="1" via=":obstacles_5_obstacles_6_0_1" dir="s" state="M"/>
    <connection from="sharp_1" to="sharp_2" fromLane="0" toLane="0" via=":sharp_1_sharp_2_0_0" dir="s" state="M"/>
    <connection from="sharp_1" to="sharp_2" fromLane="1" toLane="1" via=":sharp_1_sharp_2_0_1" dir="s" state="M"/>
    <connection from="sharp_10" to="sharp_11" fromLane="0" toLane="0" via=":sharp_10_sharp_11_0_0" dir="s" state="M"/>
    <connection from="sharp_10" to="sharp_11" fromLane="1" toLane="1" via=":sharp_10_sharp_11_0_1" dir="s" state="M"/>
    <connection from="sharp_11" to="obstacles_1" fromLane="0" toLane="0" via=":sharp_11_obstacles_1_0_0" dir="s" state="M"/>
    <connection from="sharp_11" to="obstacles_1" fromLane="1" toLane="1" via=":sharp_11_obstacles_1_0_1" dir="s" state="M"/>
    <connection from="sharp_2" to="sharp_3" fromLane="0" toLane="0" via=":sharp_2_sharp_3_0_0" dir="s" state="M"/>
    <connection from="sharp_2" to="sharp_3" fromLane="1" toLane="1" via=":sharp_2_sharp_3_0_1" dir="s" state="M"/>
    <connection from="sharp_3" to="sharp_4" fromLane="0" toLane="0" via=":sharp_3_sharp_4_0_0" dir="s" state="M"/>
    <connection from="sharp_3" to="sharp_4" fromLane="1" toLane="1" via=":sharp_3_sharp_4_0_1" dir="s" state="M"/>
    <connection from="sharp_4" to="sharp_5" fromLane="0" toLane="0" via=":sharp_4_sharp_5_0_0" dir="s" state="M"/>
    <connection from="sharp_4" to="sharp_5" fromLane="1" toLane="1" via=":sharp_4_sharp_5_0_1" dir="s" state="M"/>
    <connection from="sharp_5" to="sharp_6" fromLane="0" toLane="0" via=":sharp_5_sharp_6_0_0" dir="s" state="M"/>
    <connection from="sharp_5" to="sharp_6" fromLane="1" toLane="1" via=":sharp_5_sharp_6_0_1" dir="s" state="M"/>
    <connection from="sharp_6" to="sharp_7" fromLane="0" toLane="0" via=":sharp_6_sharp_7_0_0" dir="s" state="M"/>
    <connection from="sharp_6" to="sharp_7" fromLane="1" toLane="1" via=":sharp_6_sharp_7_0_1" dir="s" state="M"/>
    <connection from="sharp_7" to="sharp_8" fromLane="0" toLane="0" via=":sharp_7_sharp_8_0_0" dir="s" state="M"/>
    <connection from="sharp_7" to="sharp_8" fromLane="1" toLane="1" via=":sharp_7_sharp_8_0_1" dir="s" state="M"/>
    <connection from="sharp_8" to="sharp_9" fromLane="0" toLane="0" via=":sharp_8_sharp_9_0_0" dir="s" state="M"/>
    <connection from="sharp_8" to="sharp_9" fromLane="1" toLane="1" via=":sharp_8_sharp_9_0_1" dir="s" state="M"/>
    <connection from="sharp_9" to="sharp_10" fromLane="0" toLane="0" via=":sharp_9_sharp_10_0_0" dir="s" state="M"/>
    <connection from="sharp_9" to="sharp_10" fromLane="1" toLane="1" via=":sharp_9_sharp_10_0_1" dir="s" state="M"/>
    <connection from="straight_1" to="straight_2" fromLane="0" toLane="0" via=":straight_1_straight_2_0_0" dir="s" state="M"/>
    <connection from="straight_1" to="straight_2" fromLane="1" toLane="1" via=":straight_1_straight_2_0_1" dir="s" state="M"/>
    <connection from="straight_2" to="straight_3" fromLane="0" toLane="0" via=":straight_2_straight_3_0_0" dir="s" state="M"/>
    <connection from="straight_2" to="straight_3" fromLane="1" toLane="1" via=":straight_2_straight_3_0_1" dir="s" state="M"/>
    <connection from="straight_3" to="straight_4" fromLane="0" toLane="0" via=":straight_3_straight_4_0_0" dir="s" state="M"/>
    <connection from="straight_3" to="straight_4" fromLane="1" toLane="1" via=":straight_3_straight_4_0_1" dir="s" state="M"/>
    <connection from="straight_4" to="straight_5" fromLane="0" toLane="0" via=":straight_4_straight_5_0_0" dir="s" state="M"/>
    <connection from="straight_4" to="straight_5" fromLane="1" toLane="1" via=":straight_4_straight_5_0_1" dir="s" state="M"/>
    <connection from="straight_5" to="straight_6" fromLane="0" toLane="0" via=":straight_5_straight_6_0_0" dir="s" state="M"/>
    <connection from="straight_5" to="straight_6" fromLane="1" toLane="1" via=":straight_5_straight_6_0_1" dir="s" state="M"/>
    <connection from="straight_6" to="gentle_1" fromLane="0" toLane="0" via=":straight_6_gentle_1_0_0" dir="s" state="M"/>
    <connection from="straight_6" to="gentle_1" fromLane="1" toLane="1" via=":straight_6_gentle_1_0_1" dir="s" state="M"/>

    <connection from=":gentle_1_gentle_2_0" to="gentle_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":gentle_1_gentle_2_0" to="gentle_2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":gentle_2_gentle_3_0" to="gentle_3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":gentle_2_gentle_3_0" to="gentle_3" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":gentle_3_gentle_4_0" to="gentle_4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":gentle_3_gentle_4_0" to="gentle_4" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":gentle_4_sharp_1_0" to="sharp_1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":gentle_4_sharp_1_0" to="sharp_1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":obstacles_1_obstacles_2_0" to="obstacles_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":obstacles_1_obstacles_2_0" to="obstacles_2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":obstacles_2_obstacles_3_0" to="obstacles_3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":obstacles_2_obstacles_3_0" to="obstacles_3" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":obstacles_3_obstacles_4_0" to="obstacles_4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":obstacles_3_obstacles_4_0" to="obstacles_4" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":obstacles_4_obstacles_5_0" to="obstacles_5" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":obstacles_4_obstacles_5_0" to="obstacles_5" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":obstacles_5_obstacles_6_0" to="obstacles_6" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":obstacles_5_obstacles_6_0" to="obstacles_6" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_10_sharp_11_0" to="sharp_11" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_10_sharp_11_0" to="sharp_11" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_11_obstacles_1_0" to="obstacles_1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_11_obstacles_1_0" to="obstacles_1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_1_sharp_2_0" to="sharp_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_1_sharp_2_0" to="sharp_2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_2_sharp_3_0" to="sharp_3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_2_sharp_3_0" to="sharp_3" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_3_sharp_4_0" to="sharp_4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_3_sharp_4_0" to="sharp_4" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_4_sharp_5_0" to="sharp_5" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_4_sharp_5_0" to="sharp_5" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_5_sharp_6_0" to="sharp_6" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_5_sharp_6_0" to="sharp_6" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_6_sharp_7_0" to="sharp_7" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_6_sharp_7_0" to="sharp_7" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_7_sharp_8_0" to="sharp_8" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_7_sharp_8_0" to="sharp_8" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_8_sharp_9_0" to="sharp_9" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_8_sharp_9_0" to="sharp_9" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":sharp_9_sharp_10_0" to="sharp_10" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":sharp_9_sharp_10_0" to="sharp_10" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":straight_1_straight_2_0" to="straight_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":straight_1_straight_2_0" to="straight_2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":straight_2_straight_3_0" to="straight_3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":straight_2_straight_3_0" to="straight_3" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":straight_3_straight_4_0" to="straight_4" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":straight_3_straight_4_0" to="straight_4" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":straight_4_straight_5_0" to="straight_5" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":straight_4_straight_5_0" to="straight_5" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":straight_5_straight_6_0" to="straight_6" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":straight_5_straight_6_0" to="straight_6" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":straight_6_gentle_1_0" to="gentle_1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":straight_6_gentle_1_0" to="gentle_1" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
