<?xml version="1.0" encoding="utf-8"?>
<rhubarbResult>
  <metadata>
    <soundFile>/home/me/very.wav</soundFile>
    <duration>1.20</duration>
  </metadata>
  <mouthCues>
    <mouthCue start="0.00" end="0.10">X</mouthCue>
    <mouthCue start="0.10" end="0.30">G</mouthCue>
    <mouthCue start="0.30" end="0.55">E</mouthCue>
    <mouthCue start="0.55" end="0.80">H</mouthCue>
    <mouthCue start="0.80" end="1.00">F</mouthCue>
    <mouthCue start="1.00" end="1.20">A</mouthCue>
  </mouthCues>
</rhubarbResult>
