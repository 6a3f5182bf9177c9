// The headless lcm-spy check: lcm-spy decodes a channel with the generated Java class
// whose fingerprint matches the message (lcm.spy.LCMTypeDatabase); this does the same
// for captured messages: java DecodeCaptured FILE... prints what the classes decode.
import java.io.DataInputStream;
import java.io.FileInputStream;
import java.nio.file.Files;
import java.nio.file.Paths;
import lcm.lcm.LCMDataInputStream;

public class DecodeCaptured {
    public static void main(String[] args) throws Exception {
        for (String f : args) {
            byte[] b = Files.readAllBytes(Paths.get(f));
            long fp = new DataInputStream(new java.io.ByteArrayInputStream(b)).readLong();
            if (fp == rths_lcm.telemetry.LCM_FINGERPRINT) {
                rths_lcm.telemetry m = new rths_lcm.telemetry(b);
                StringBuilder s = new StringBuilder();
                s.append("telemetry first_seq=").append(m.first_seq).append(" table_id=").append(m.table_id)
                 .append(" n_samples=").append(m.n_samples).append(" n_channels=").append(m.n_channels)
                 .append(" row0=");
                for (int k = 0; k < m.n_channels; k++) s.append(k == 0 ? "" : ",").append(Double.toString(m.data[0][k]));
                System.out.println(s);
            } else if (fp == rths_lcm.channel_table.LCM_FINGERPRINT) {
                rths_lcm.channel_table m = new rths_lcm.channel_table(b);
                System.out.println("channel_table table_id=" + m.table_id + " n=" + m.n + " names=" + String.join(",", m.name)
                                   + " units=" + String.join(",", m.unit));
            } else {
                System.out.println("unknown fingerprint " + Long.toHexString(fp));
            }
        }
    }
}
