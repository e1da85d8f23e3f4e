// Test harness for lcm-spy (tests/python/test_runtime_spy.py): runs the real lcm.spy.Spy window
// (headless under Xvfb) with psvf_lcm.jar on the class path, lets it listen for a while, opens
// the decoded viewer of one channel (Spy's own viewer, handed to the channel once it is in its
// window), saves a screenshot, and prints what Spy decoded per channel:
//   CHANNEL <name> <decoded class or -> <messages received> <decode errors>
// It sits in package lcm.spy to read Spy's channel table.
package lcm.spy;

import java.awt.Rectangle;
import java.awt.Robot;
import java.awt.Toolkit;
import java.awt.image.BufferedImage;
import java.io.File;
import javax.imageio.ImageIO;
import javax.swing.SwingUtilities;

public class SpyCheck {
  public static void main(String[] args) throws Exception {
    String url = args[0];
    double seconds = Double.parseDouble(args[1]);
    String png = args[2];
    String viewChannel = args.length > 3 ? args[3] : "";
    final Spy spy = new Spy(url);
    Thread.sleep((long) (seconds * 1000 * 0.6));
    if (!viewChannel.isEmpty()) {
      SwingUtilities.invokeAndWait(() -> {
        ChannelData cd = spy.channelMap.get(viewChannel);
        if (cd != null) {
          // Spy.createViewer(cd) stores the new ObjectPanel in cd.viewer before it puts it in its
          // window, and Spy's receive thread meanwhile hands each message of the channel to
          // cd.viewer.setObject, which looks up the panel's window: a message arriving in that
          // gap throws a NullPointerException that Spy counts as an undecodable message on the
          // viewed channel. So the viewer is built on a stand-in for the channel and given to
          // the channel only once it is in its window.
          ChannelData building = new ChannelData();
          building.name = cd.name;
          building.cls = cd.cls;
          building.last = cd.last;
          building.last_utime = cd.last_utime;
          spy.createViewer(building);
          building.viewerFrame.setBounds(805, 0, 470, 420);  // beside the channel list
          cd.viewerFrame = building.viewerFrame;
          cd.viewer = building.viewer;
        }
      });
    }
    Thread.sleep((long) (seconds * 1000 * 0.4));
    Rectangle screen = new Rectangle(Toolkit.getDefaultToolkit().getScreenSize());
    BufferedImage img = new Robot().createScreenCapture(screen);
    ImageIO.write(img, "png", new File(png));
    final StringBuilder out = new StringBuilder();
    SwingUtilities.invokeAndWait(() -> {
      for (ChannelData cd : spy.channelList) {
        out.append("CHANNEL ").append(cd.name).append(' ')
            .append(cd.cls == null ? "-" : cd.cls.getName()).append(' ')
            .append(cd.nreceived).append(' ').append(cd.nerrors).append('\n');
      }
    });
    System.out.print(out);
    System.out.flush();
    System.exit(0);
  }
}
