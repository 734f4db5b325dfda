/* Prints, as one line of `key=value` pairs, the libvpx ABI facts that
 * src/encode/webm/vpx_abi.rs relies on: ABI version numbers, the sizes and
 * field offsets of the structs mien touches, and the enum and #define values
 * it passes. Compiled against a libvpx's public headers by
 * tools/vpx-abi.sh (each release of a libvpx checkout) and by the test
 * `vpx_abi_table_matches_the_installed_headers` (the system's headers). */
#include <stddef.h>
#include <stdio.h>
#include "vpx/vpx_encoder.h"
#include "vpx/vpx_decoder.h"
#include "vpx/vp8cx.h"
#include "vpx/vp8dx.h"

#define P(name, value) printf("%s=%ld ", name, (long)(value))
#define OFF(type, field) P(#type "." #field, offsetof(type, field))

int main(void) {
  P("encoder_abi", VPX_ENCODER_ABI_VERSION);
  P("decoder_abi", VPX_DECODER_ABI_VERSION);
  P("sizeof.vpx_codec_ctx_t", sizeof(vpx_codec_ctx_t));
  P("sizeof.vpx_codec_enc_cfg_t", sizeof(vpx_codec_enc_cfg_t));
  OFF(vpx_codec_enc_cfg_t, g_threads);
  OFF(vpx_codec_enc_cfg_t, g_w);
  OFF(vpx_codec_enc_cfg_t, g_h);
  OFF(vpx_codec_enc_cfg_t, g_timebase);
  OFF(vpx_codec_enc_cfg_t, g_pass);
  OFF(vpx_codec_enc_cfg_t, g_lag_in_frames);
  OFF(vpx_codec_enc_cfg_t, rc_dropframe_thresh);
  OFF(vpx_codec_enc_cfg_t, rc_end_usage);
  OFF(vpx_codec_enc_cfg_t, rc_min_quantizer);
  OFF(vpx_codec_enc_cfg_t, rc_max_quantizer);
  OFF(vpx_codec_enc_cfg_t, kf_mode);
  OFF(vpx_codec_enc_cfg_t, kf_min_dist);
  OFF(vpx_codec_enc_cfg_t, kf_max_dist);
  P("sizeof.vpx_codec_dec_cfg_t", sizeof(vpx_codec_dec_cfg_t));
  OFF(vpx_codec_dec_cfg_t, threads);
  OFF(vpx_codec_dec_cfg_t, w);
  OFF(vpx_codec_dec_cfg_t, h);
  P("sizeof.vpx_image_t", sizeof(vpx_image_t));
  OFF(vpx_image_t, fmt);
  OFF(vpx_image_t, d_w);
  OFF(vpx_image_t, d_h);
  OFF(vpx_image_t, planes);
  OFF(vpx_image_t, stride);
  P("sizeof.vpx_codec_cx_pkt_t", sizeof(vpx_codec_cx_pkt_t));
  OFF(vpx_codec_cx_pkt_t, kind);
  OFF(vpx_codec_cx_pkt_t, data.frame.buf);
  OFF(vpx_codec_cx_pkt_t, data.frame.sz);
  OFF(vpx_codec_cx_pkt_t, data.frame.pts);
  OFF(vpx_codec_cx_pkt_t, data.frame.flags);
  P("VPX_CODEC_OK", VPX_CODEC_OK);
  P("VPX_CODEC_CX_FRAME_PKT", VPX_CODEC_CX_FRAME_PKT);
  P("VPX_FRAME_IS_KEY", VPX_FRAME_IS_KEY);
  P("VPX_RC_ONE_PASS", VPX_RC_ONE_PASS);
  P("VPX_Q", VPX_Q);
  P("VPX_KF_AUTO", VPX_KF_AUTO);
  P("VPX_IMG_FMT_I420", VPX_IMG_FMT_I420);
  P("VPX_CS_BT_601", VPX_CS_BT_601);
  P("VPX_DL_GOOD_QUALITY", VPX_DL_GOOD_QUALITY);
  P("VP8E_SET_CPUUSED", VP8E_SET_CPUUSED);
  P("VP8E_SET_ENABLEAUTOALTREF", VP8E_SET_ENABLEAUTOALTREF);
  P("VP8E_SET_CQ_LEVEL", VP8E_SET_CQ_LEVEL);
  P("VP9E_SET_COLOR_SPACE", VP9E_SET_COLOR_SPACE);
  printf("\n");
  return 0;
}
